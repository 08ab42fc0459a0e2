"""Entry point of ``signretarget``: no arguments opens the GUI, otherwise the CLI.

``signretarget gui [FILE]`` opens the window (on FILE), ``signretarget --self-test
[PNG]`` runs the window's release check (:mod:`app.self_test`), anything else goes to
the command line of :mod:`core.cli` (``--version``, ``--help`` and the subcommands).
"""

from __future__ import annotations

import sys


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ("gui",):
        from .main_window import run
        return run(argv[1:])
    if argv[0] == "--self-test":
        from .self_test import run
        return run(argv[1:])
    from core.cli import cmd_evaluate, main as cli_main
    from .report_render import render_panels  # imports pyvista only when it first draws
    cmd_evaluate.RENDERER = render_panels
    return cli_main(argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
