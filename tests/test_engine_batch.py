"""Engine: whole-library batches -- serial, process pool and Dask give the same files;
resumable; cancel keeps finished clips; the CLI."""

import subprocess
import sys

import numpy as np
import pytest

from core.batch import run_batch
from core.batch.tasks import output_folder
from core.model.library import load_library, write_library

TARGETS = ["Lisa", "Lili"]


def drain(gen):
    items = []
    while True:
        try:
            items.append(next(gen))
        except StopIteration as stop:
            return items, stop.value


@pytest.fixture
def five(lib, tmp_path):
    clips = [lib.load(g) for g in ("EYE", "CLAP", "HEART", "CHIN", "HELLO")]
    return write_library(tmp_path / "five", clips, name="Five", character="Joe",
                         provenance={"kind": "authored"})


def outputs(folder):
    """{(target folder, file): dof} of a batch output."""
    out = {}
    for d in sorted(p for p in folder.iterdir() if p.is_dir()):
        lib = load_library(d)
        for e, clip in lib.clips():
            out[d.name, e.file] = clip.dof
    return out


def test_serial_pool_and_dask_give_the_same_files(five, tmp_path):
    from distributed import LocalCluster
    items, written = drain(run_batch(five, TARGETS, tmp_path / "serial", workers=1, chunk=2))
    assert [p.name for p in written] == ["five-lisa", "five-lili"]
    assert items[-1][:2] == (10, 10)
    serial = outputs(tmp_path / "serial")
    assert len(serial) == 10
    _, w2 = drain(run_batch(five, TARGETS, tmp_path / "pool", workers=2, chunk=2))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cl:
        _, w3 = drain(run_batch(five, TARGETS, tmp_path / "dask", scheduler=cl.scheduler_address, chunk=2))
    for other in ("pool", "dask"):
        got = outputs(tmp_path / other)
        assert got.keys() == serial.keys()
        for k in serial:
            np.testing.assert_array_equal(got[k], serial[k])
    lib = load_library(written[1])
    assert lib.character == "Lili" and lib.provenance["target"] == "Lili"
    assert lib.glosses() == five.glosses()
    assert lib.load("EYE").provenance["kind"] == "retargeted"


def test_cancel_keeps_finished_clips_and_a_rerun_resumes(five, tmp_path):
    polls = []

    def stop_after_two_tasks():
        polls.append(1)
        return len(polls) >= 2

    out = tmp_path / "out"
    items, written = drain(run_batch(five, ["Lisa"], out, workers=1, chunk=2, should_stop=stop_after_two_tasks))
    assert written == []
    folder = output_folder(out, five, type("T", (), {"name": "Lisa"}))
    done = sorted(p.name for p in folder.glob("*.sgclip"))
    assert len(done) == 2 and not (folder / "library.json").exists()
    mtimes = {p: p.stat().st_mtime_ns for p in folder.glob("*.sgclip")}
    items, written = drain(run_batch(five, ["Lisa"], out, workers=1, chunk=2))
    assert items[0][:2] == (2, 5)                      # the two written clips count as done
    assert written == [folder] and len(load_library(folder)) == 5
    assert all(p.stat().st_mtime_ns == t for p, t in mtimes.items())     # not redone


def test_cli_batch(five, tmp_path):
    cmd = [sys.executable, "-m", "core", "batch", str(five.folder), "--targets", "YuXin",
           "-o", str(tmp_path / "cli"), "--workers", "1", "--quiet"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().endswith("five-yuxin")
    assert len(load_library(tmp_path / "cli" / "five-yuxin")) == 5
    bad = subprocess.run(cmd[:6] + ["Nobody", "-o", str(tmp_path / "x")], capture_output=True, text=True)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1
    h = subprocess.run([sys.executable, "-m", "core", "batch", "--help"], capture_output=True, text=True)
    assert h.returncode == 0 and "--scheduler" in h.stdout
