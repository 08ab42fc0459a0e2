"""core.editing.recovery: write, list (only dead writers), restore as a modified document, discard."""

import copy
import json
import os
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from conftest import sweep_clip
from core.model.clip import ContactPin
from core.editing import AddPin, SetKeys, SetPoint, open_document, recovery
from core.errors import SignRetargetError
from core.model.skeleton import dof

EL = dof("r_elbow_flexion")


def _dead_pid():
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_write_pending_restore_discard(tmp_path):
    clip = sweep_clip(20)
    clip.save(tmp_path / "w.sgclip")
    from core.model.clip import load_clip
    doc = open_document(load_clip(tmp_path / "w.sgclip"))
    doc.stack.push(SetKeys(doc, [4], [EL], [1.1]))
    doc.stack.push(AddPin(doc, ContactPin("r_carpal_distal_phalanx_2_tip", "menton_pt", 2, 9)))
    doc.stack.push(SetPoint(doc, "menton_pt", "skullbase", [0.0, -0.11, 0.08]))
    folder = tmp_path / "rec"
    rec = recovery.write(doc, folder, recovery.new_id())
    assert recovery.pending(folder) == []                      # its writer (us) is alive
    assert len(recovery.pending(folder, include_own=True)) == 1
    meta = json.loads(rec.meta_path.read_text())
    meta["pid"] = _dead_pid()
    rec.meta_path.write_text(json.dumps(meta))
    (folder / "broken.json").write_text("{not json")
    (folder / "half.sgclip").write_text("{}")
    found = recovery.pending(folder)
    assert [r.id for r in found] == [rec.id]
    back = recovery.restore(found[0])
    assert back.modified and back.path == str(tmp_path / "w.sgclip")
    assert np.allclose(back.clip.dof, doc.clip.dof, atol=1e-9, rtol=0)   # saved to 1e-9 degree
    assert back.clip.pins == doc.clip.pins
    assert np.array_equal(back.character.point_offset, doc.character.point_offset)
    back.stack.undo()                                          # back to the file on disk
    assert np.array_equal(back.clip.dof, load_clip(tmp_path / "w.sgclip").dof) and back.clip.pins == []
    recovery.discard(found[0])
    assert recovery.pending(folder) == [] and not rec.clip_path.exists()


# ---- damaged recovery folders (issue 27 item 2) ------------------------------------------------


def _good(folder, gloss="GOOD", pid=None):
    """A complete recovery of a dead writer in ``folder``: (Recovery, meta dict)."""
    doc = open_document(sweep_clip(12, gloss=gloss))
    doc.stack.push(SetKeys(doc, [4], [EL], [1.1]))
    rec = recovery.write(doc, folder, recovery.new_id())
    meta = json.loads(rec.meta_path.read_text())
    meta["pid"] = _dead_pid() if pid is None else pid
    rec.meta_path.write_text(json.dumps(meta))
    return rec, meta


def _variant(folder, base_rec, meta, name):
    """A copy of ``base_rec`` under id ``name`` with the JSON side ``meta`` (dict or text)."""
    (folder / f"{name}.sgclip").write_bytes(base_rec.clip_path.read_bytes())
    text = meta if isinstance(meta, str) else json.dumps(meta)
    (folder / f"{name}.json").write_text(text)
    return recovery.Recovery(name, folder, meta if isinstance(meta, dict) else {})


def _scan_in_thread(folder, timeout=60.0):
    """scan(folder) in a thread: a read that blocks (a FIFO) fails the test, not hangs it."""
    out = {}
    t = threading.Thread(target=lambda: out.setdefault("scan", recovery.scan(folder)), daemon=True)
    t.start()
    t.join(timeout)
    assert not t.is_alive(), "reading the recovery folder blocked"
    return out["scan"]


def test_damaged_recovery_files_are_skipped_with_a_note(tmp_path):
    """Each file of issue 27 item 2 is skipped with a line naming it, never raises, never
    blocks; the good recovery beside them is still offered and restores."""
    folder = tmp_path / "rec"
    good, meta = _good(folder)
    bad = {}
    m = copy.deepcopy(meta); m["time"] = "abc"; bad["time_text"] = m
    m = copy.deepcopy(meta); m["pid"] = 10 ** 30; bad["huge_pid"] = m
    m = copy.deepcopy(meta); m["settings"] = {"x": "DEEP"}
    bad["nested"] = json.dumps(m).replace('"DEEP"', "[" * 5000 + "]" * 5000)
    m = copy.deepcopy(meta); m["character"]["extra_points"] = []
    m["extra_points"] = {"tip": {"joint": "r_wrist", "offset": "xy"}}; bad["xy_offset"] = m
    m = copy.deepcopy(meta); m["character"]["extra_points"] = [
        {"name": "tip", "joint": "r_wrist", "offset": "xy"}]; bad["xy_in_character"] = m
    m = copy.deepcopy(meta); m["character"] = "Joe"; bad["character_text"] = m
    m = copy.deepcopy(meta); m["version"] = 99; bad["version"] = m
    m = copy.deepcopy(meta); m["path"] = ["a"]; bad["path_list"] = m
    recs = {k: _variant(folder, good, v, k) for k, v in bad.items()}
    recs["deep_text"] = _variant(folder, good, '{"format": "signretarget-recovery", "x": '
                                 + "[" * 100000 + "]" * 100000 + "}", "deep_text")
    os.mkfifo(folder / "x.json")
    (folder / "x.sgclip").write_bytes(good.clip_path.read_bytes())
    _variant(folder, good, {**meta, "title": "FIFO CLIP"}, "fifo_clip")
    (folder / "fifo_clip.sgclip").unlink()
    os.mkfifo(folder / "fifo_clip.sgclip")
    (folder / "adir.json").mkdir()
    (folder / "big.json").write_bytes(b" " * (recovery.MAX_META_BYTES + 1))
    (folder / "big.sgclip").write_bytes(good.clip_path.read_bytes())
    os.symlink("/dev/zero", folder / "zero.json")
    s = _scan_in_thread(folder)
    assert [r.id for r in s.found] == [good.id]
    for name in list(bad) + ["deep_text", "x", "adir", "big", "zero"]:
        assert sum(f"{name}.json" in line for line in s.skipped) == 1, (name, s.skipped)
    assert all("\n" not in line for line in s.skipped)
    assert recovery.restore(s.found[0]).modified
    for name, rec in recs.items():                  # restore checks again, never a crash
        with pytest.raises(SignRetargetError, match="cannot be read"):
            recovery.restore(rec)


def _dead():
    if not hasattr(_dead, "pid"):
        _dead.pid = _dead_pid()
    return _dead.pid


POOL = ["abc", "", "xy", 10 ** 30, -1, 0, 1.5, -1e300, True, False, None, [], {}, [1, 2],
        ["a", "b", "c"], {"a": 1}, [[[[[]]]]], "/dev/zero", "../../etc/passwd", "\u00e9" * 50,
        [0.0, 0.0], [0.0, 0.0, "z"], [1e308, 0, 0], 2 ** 31, 2 ** 63, "r_wrist", "Joe"]
BYTES = [b"NaN", b"1e400", b"[" * 200, b"\x00", b"\xff", b"}", b'"', b"9" * 500, b"\n"]


def _paths(v, at=()):
    yield at
    if isinstance(v, dict):
        for k, x in v.items():
            yield from _paths(x, at + (k,))
    elif isinstance(v, list):
        for i, x in enumerate(v[:8]):
            yield from _paths(x, at + (i,))


def _mutate(meta, rng):
    """A mutated recovery JSON side: structured (a value replaced, a key dropped or added,
    legacy extra points) or byte-level (flipped, cut, a literal inserted)."""
    m = copy.deepcopy(meta)
    for _ in range(int(rng.integers(1, 4))):
        paths = [p for p in _paths(m) if p and (len(p) == 1 or rng.random() < 0.5)]
        at = paths[int(rng.integers(len(paths)))]
        parent = m
        for k in at[:-1]:
            parent = parent[k]
        op = rng.integers(4)
        if op == 0 and isinstance(parent, dict):
            del parent[at[-1]]
        elif op == 1 and isinstance(parent, dict):
            parent[str(rng.choice(["extra_points", "time", "pid", "zz", "settings"]))] = \
                POOL[int(rng.integers(len(POOL)))]
        elif op == 2:
            m["extra_points"] = {"p": {"joint": POOL[int(rng.integers(len(POOL)))],
                                       "offset": POOL[int(rng.integers(len(POOL)))]}}
            if isinstance(m.get("character"), dict):
                m["character"]["extra_points"] = []
        else:
            parent[at[-1]] = copy.deepcopy(POOL[int(rng.integers(len(POOL)))])
    data = json.dumps(m).encode()
    if rng.random() < 0.3:
        b = bytearray(data)
        for _ in range(int(rng.integers(1, 4))):
            i = int(rng.integers(len(b) + 1))
            r = rng.integers(3)
            if r == 0 and b:
                b[min(i, len(b) - 1)] = int(rng.integers(256))
            elif r == 1:
                b = b[:i]
            else:
                b[i:i] = BYTES[int(rng.integers(len(BYTES)))]
        data = bytes(b)
    return data


def fuzz_recoveries(folder: Path, n: int, seed: int = 24027) -> dict:
    """``n`` mutated recoveries, 20 at a time in ``folder``: counts of exceptions at
    start-up (scan) and on restore (anything but SignRetargetError), and of those
    offered and restored."""
    rng = np.random.default_rng(seed)
    good, meta = _good(folder / "seed", pid=_dead())
    counts = {"files": 0, "scan_raised": 0, "restore_raised": 0, "offered": 0, "restored": 0,
              "refused_on_restore": 0}
    for start in range(0, n, 20):
        batch = folder / f"b{start}"
        batch.mkdir()
        ids = []
        for k in range(min(20, n - start)):
            rid = f"f{k}"
            (batch / f"{rid}.json").write_bytes(_mutate(meta, rng))
            clip = good.clip_path.read_bytes()
            if rng.random() < 0.15:
                clip = clip[: int(rng.integers(len(clip)))]
            (batch / f"{rid}.sgclip").write_bytes(clip)
            ids.append(rid)
        counts["files"] += len(ids)
        try:
            s = recovery.scan(batch)
        except Exception:          # noqa: BLE001 -- counted: the test wants 0
            counts["scan_raised"] += 1
            continue
        counts["offered"] += len(s.found)
        offered = {r.id for r in s.found}
        for rid in ids:
            try:
                raw = json.loads((batch / f"{rid}.json").read_bytes())
            except (ValueError, RecursionError):
                raw = {}
            try:
                recovery.restore(recovery.Recovery(rid, batch, raw if isinstance(raw, dict) else {}))
                counts["restored"] += 1
            except SignRetargetError:
                counts["refused_on_restore"] += 1 if rid in offered else 0
            except Exception:      # noqa: BLE001
                counts["restore_raised"] += 1
    return counts


def test_fuzz_recovery_files_quick(tmp_path):
    c = fuzz_recoveries(tmp_path, 100)
    assert c["files"] == 100 and c["scan_raised"] == 0 and c["restore_raised"] == 0, c
    assert c["refused_on_restore"] == 0, c            # what is offered can be restored
    assert 0 < c["offered"] < 100, c


@pytest.mark.fuzz
def test_fuzz_recovery_files_long(tmp_path):
    c = fuzz_recoveries(tmp_path, 10_000)
    print("recovery fuzz:", c)
    assert c["scan_raised"] == 0 and c["restore_raised"] == 0 and c["refused_on_restore"] == 0, c
