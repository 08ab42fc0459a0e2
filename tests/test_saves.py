"""Saves: killed writes leave a readable library and no leftovers after the next save."""

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from core.io.atomic import clean_leftovers, exchange, is_leftover, temp_prefix, write_bytes_atomic
from core.model.clip import Clip
from core.errors import FormatError
from core.model.library import load_library, write_library
from core.model.skeleton import N_DOF

def _writer(folder: Path) -> int:
    """Fork a process that rewrites the library at ``folder`` forever; returns its pid
    once it is about to start writing."""
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:   # the child: never returns
        try:
            os.close(r)
            clips = [Clip(dof=np.full((30, N_DOF), 0.01 * k), gloss=f"W{k}") for k in range(12)]
            os.write(w, b"r")
            k = 0
            while True:
                k += 1
                write_library(folder, clips, name=f"round {k}")
        finally:
            os._exit(0)
    os.close(w)
    assert os.read(r, 1) == b"r"
    os.close(r)
    return pid


def _clips(n=3, tag="x", frames=4):
    return [Clip(dof=np.zeros((frames, N_DOF)), gloss=f"{tag}{k}") for k in range(n)]


def _names(folder: Path):
    return sorted(p.name for p in folder.parent.iterdir() if p.name.startswith("." + folder.name + "."))


def test_kill_during_write_library_50_times(tmp_path):
    folder = tmp_path / "lib"
    write_library(folder, _clips(12, "W", 30), name="first")
    rng = random.Random(13)
    leftovers_seen = 0
    for i in range(50):
        pid = _writer(folder)
        time.sleep(rng.uniform(0.0, 0.15))
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        leftovers_seen += len(_names(folder))    # what the kill left (the open below cleans it)
        lib = load_library(folder)                 # always a complete, readable library
        assert len(lib) == 12 and all(c.n_frames == 30 for _, c in lib.clips())
    write_library(folder, _clips(2), name="after")
    assert _names(folder) == []                   # the next save removed every leftover
    assert load_library(folder).name == "after"
    assert leftovers_seen > 0, "no kill landed inside a write: the test did not test anything"


def test_users_own_old_folder_is_kept(tmp_path):
    folder = tmp_path / "lib"
    mine = tmp_path / ".lib.old"
    mine.mkdir()
    (mine / "precious.txt").write_text("mine")
    write_library(folder, _clips(), name="a")
    write_library(folder, _clips(), name="b")
    assert (mine / "precious.txt").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == [".lib.old", "lib"]


def test_a_folder_that_is_not_a_library_is_not_replaced(tmp_path):
    folder = tmp_path / "photos"
    folder.mkdir()
    (folder / "cat.jpg").write_bytes(b"x")
    with pytest.raises(FormatError, match="not a library"):
        write_library(folder, _clips())
    assert (folder / "cat.jpg").exists()
    empty = tmp_path / "empty"
    empty.mkdir()
    assert len(write_library(empty, _clips())) == 3


def test_leftover_rules(tmp_path):
    target = tmp_path / "a.sgclip"
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    theirs = tmp_path / f".a.sgclip.sr-tmp-{dead}-abc123"
    live = tmp_path / f".a.sgclip.sr-tmp-{os.getppid()}-abc123"   # a live process: not ours to delete
    mine_new = tmp_path / (temp_prefix(target) + "zz")
    other = tmp_path / ".b.sgclip.sr-tmp-1-x"
    for p in (theirs, live, mine_new, other):
        p.write_bytes(b"partial")
    assert is_leftover(theirs, "a.sgclip") and not is_leftover(live, "a.sgclip")
    assert not is_leftover(mine_new, "a.sgclip") and not is_leftover(other, "a.sgclip")
    old = time.time() - 3600
    os.utime(mine_new, (old, old))    # this pid, but from before this process started
    assert is_leftover(mine_new, "a.sgclip")
    write_bytes_atomic(target, b"new")
    assert not theirs.exists() and not mine_new.exists() and live.exists() and other.exists()
    assert clean_leftovers(target) == 0


def test_exchange_swaps_two_folders(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    (a / "1").write_text("a")
    exchange(a, b)
    assert (b / "1").read_text() == "a" and not (a / "1").exists()
