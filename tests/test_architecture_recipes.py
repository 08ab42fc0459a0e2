"""The four recipes of docs/architecture.md, each followed here exactly as written there:
add a command, add a panel (add a stage and add a file format are shown by
tests/test_stage_sequence.py::test_recipe_add_a_stage_runs_in_all_three_runners and
tests/test_formats_registry.py), and the layering they rely on: no import circle crosses
folders."""

import sys
import textwrap
from collections import defaultdict
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


# --- add a command -------------------------------------------------------------------

COMMAND = '''
"""signretarget hello: the recipe's example command."""


def register(sub):
    p = sub.add_parser("hello", help="say hello to a bundled character")
    p.add_argument("character")
    p.set_defaults(func=run)


def run(args) -> int:
    from core.model.characters import get_character
    ch = get_character(args.character)
    print(f"hello {ch.name}")
    return 0
'''


def test_recipe_add_a_command(tmp_path, monkeypatch, capsys):
    """A module ``cmd_<name>.py`` beside the others with ``register(sub)``: the command line
    finds it, ``--help`` lists it, and bad input goes through the one error path."""
    import core.cli as cli
    (tmp_path / "cmd_hello.py").write_text(textwrap.dedent(COMMAND), encoding="utf-8")
    monkeypatch.setattr(cli, "__path__", list(cli.__path__) + [str(tmp_path)])
    monkeypatch.delitem(sys.modules, "core.cli.cmd_hello", raising=False)
    try:
        assert cli.main(["hello", "Lisa"]) == 0
        assert capsys.readouterr().out.strip() == "hello Lisa"
        with pytest.raises(SystemExit):
            cli.main(["--help"])
        assert "hello" in capsys.readouterr().out
        assert cli.main(["hello", str(tmp_path / "nobody.character.json")]) == 2
        err = capsys.readouterr().err
        assert err.startswith("signretarget: error:") and "nobody.character.json" in err
    finally:
        sys.modules.pop("core.cli.cmd_hello", None)


def test_every_command_module_follows_the_recipe():
    import importlib
    import pkgutil

    import core.cli as cli
    names = [m.name for m in pkgutil.iter_modules(cli.__path__) if m.name.startswith("cmd_")]
    assert len(names) >= 15
    for n in names:
        assert callable(getattr(importlib.import_module(f"core.cli.{n}"), "register", None)), n


# --- add a panel ---------------------------------------------------------------------

@pytest.mark.gui
def test_recipe_add_a_panel(make_window, qtbot, lib, open_word):
    """A panel is a widget given the window's session: it reads the session and listens to
    its events (never the window's attributes), and is docked with ``window.dock``."""
    from PySide6.QtCore import Qt
    from PySide6.QtWidgets import QLabel

    class ContactPanel(QLabel):
        """Shows the key pair's distance at the contact frame of the latest result."""

        def __init__(self, session, parent=None):
            super().__init__("no result", parent)
            self.session = session
            self.results = 0
            session.result_changed.connect(self.on_result)
            session.clip_opened.connect(lambda clip: self.setText(f"{clip.gloss}: retargeting"))

        def on_result(self, result, how):
            if result is None:
                return
            self.results += 1
            self.setText(f"{self.session.gloss}: {len(result.clip.dof)} frames ({how})")

    w = make_window()
    panel = ContactPanel(w.session)
    w.dock("Contact", panel, Qt.RightDockWidgetArea)
    w.set_library(lib)
    open_word(w, "EYE")
    qtbot.waitUntil(lambda: panel.results >= 1, timeout=60000)
    assert panel.text().startswith("EYE: ") and "(whole)" in panel.text()
    assert w.session.result is not None


# --- layers --------------------------------------------------------------------------

def _module_graph():
    import grimp
    g = grimp.build_graph("core", "app", include_external_packages=False)
    edges = defaultdict(set)
    for m in g.modules:
        for t in g.find_modules_directly_imported_by(m):
            edges[m].add(t)
    return edges


def _folder(m):
    p = m.split(".")
    return ".".join(p[:2])


def _cycles(edges):
    """Strongly connected components (more than one module) of ``edges``, iteratively."""
    index, low, on, stack, out, counter = {}, {}, set(), [], [], [0]
    for root in list(edges):
        if root in index:
            continue
        work = [(root, iter(edges.get(root, ())))]
        index[root] = low[root] = counter[0]; counter[0] += 1
        stack.append(root); on.add(root)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter[0]; counter[0] += 1
                    stack.append(w); on.add(w)
                    work.append((w, iter(edges.get(w, ()))))
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop(); on.discard(w); comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        out.append(sorted(comp))
    return out


def test_no_import_circle_crosses_folders():
    """Modules may import each other within one folder (a package's __init__ and its
    parts); a circle through modules of two folders is a knot the layers forbid."""
    pytest.importorskip("grimp")
    crossing = [c for c in _cycles(_module_graph()) if len({_folder(m) for m in c}) > 1]
    assert crossing == []


def test_cycle_finder_finds_a_planted_circle():
    edges = {"core.a.x": {"core.b.y"}, "core.b.y": {"core.a.x"}, "core.a.z": {"core.a.x"}}
    assert _cycles(edges) == [["core.a.x", "core.b.y"]]
