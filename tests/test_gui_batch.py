"""Batch retargeting: complete libraries with provenance; cancel leaves nothing half-written."""

import multiprocessing
import tempfile

import pytest

from app.batch_dialog import BatchDialog
from app.batch_job import batch_steps, output_folder
from core.model.characters import get_character
from core.model.library import load_library, write_library

from conftest import sweep_clip


def run(gen):
    items = []
    while True:
        try:
            items.append(next(gen))
        except StopIteration as stop:
            return items, stop.value


def assert_only_complete_libraries(folder, n_entries):
    hidden = [p.name for p in folder.iterdir() if p.name.startswith(".")]
    assert hidden == [], f"temporary folders left behind: {hidden}"
    libs = sorted(p for p in folder.iterdir() if p.is_dir())
    for p in libs:
        lib = load_library(p)
        assert len(lib) == n_entries
        for _e, clip in lib.clips():
            assert clip.n_frames > 0
    return libs


def test_batch_job_writes_one_library_per_target_with_provenance(small_library, tmp_path):
    joe = get_character("Joe")
    targets = [get_character("Lisa"), get_character("YuXin")]
    items, written = run(batch_steps(small_library, joe, targets, tmp_path / "out", method="paper"))
    assert [p.name for p in written] == ["test-signs-lisa", "test-signs-yuxin"]
    assert items[-1][0] == items[-1][1] == 8
    lib = load_library(written[1])
    assert lib.character == "YuXin"
    assert lib.provenance["method"] == "paper" and lib.provenance["source"] == "Joe"
    assert lib.provenance["target"] == "YuXin" and "settings" in lib.provenance
    clip = lib.load("EYE")
    assert clip.character == "YuXin" and clip.provenance["kind"] == "retargeted"
    assert_only_complete_libraries(tmp_path / "out", 4)


def test_stop_while_writing_keeps_the_previous_library(small_library, tmp_path):
    joe, lisa = get_character("Joe"), get_character("Lisa")
    out = tmp_path / "out"
    folder = output_folder(out, small_library, lisa)
    write_library(folder, [sweep_clip(5, gloss="OLD")], name="old")
    polls = []

    def stop_on_third_poll():
        polls.append(1)
        return len(polls) >= 3

    _, written = run(batch_steps(small_library, joe, [lisa], out, method="direct",
                                 should_stop=stop_on_third_poll))
    assert written == []
    assert load_library(folder).glosses() == ["OLD"]
    assert_only_complete_libraries(out, 1)


@pytest.fixture
def long_library(tmp_path):
    clips = [sweep_clip(60, gloss=f"W{k}") for k in range(4)]
    return write_library(tmp_path / "long", clips, name="Long", character="Joe")


def test_dialog_cancelled_halfway_leaves_no_half_written_library(qtbot, long_library, tmp_path, monkeypatch):
    out = tmp_path / "batch"
    scratch = tmp_path / "scratch"          # where the batch stages its clips (tempfile's folder)
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    dlg = BatchDialog(long_library, get_character("Joe"), str(out))
    qtbot.addWidget(dlg)
    dlg.method.setCurrentIndex(dlg.method.findData("paper"))
    n_targets = len(dlg.chosen_targets())
    assert n_targets == 5

    def cancel_halfway(item):
        done, total, _msg, _written = item
        if done >= total / 2 and dlg.state == "running" and not dlg._stop:
            dlg.cancel()
    dlg.show()
    dlg.start()
    dlg.worker.yielded.connect(cancel_halfway)
    with qtbot.waitSignal(dlg.batchFinished, timeout=60000) as sig:
        pass
    assert sig.args == ["cancelled"]
    libs = assert_only_complete_libraries(out, 4) if out.exists() else []
    assert len(libs) < n_targets
    assert [p.name for p in libs] == sorted(p.name for p in dlg.written)
    # the cancelled batch ended in its own thread: its processes are gone and its staging
    # folder removed before it said so (it used to be left to the garbage collector, which
    # removed the folder while the processes still wrote into it)
    assert multiprocessing.active_children() == []
    assert list(scratch.iterdir()) == []


def test_dialog_runs_to_the_end(qtbot, small_library, tmp_path):
    dlg = BatchDialog(small_library, get_character("Joe"), str(tmp_path / "all"))
    qtbot.addWidget(dlg)
    for i in range(dlg.targets.count()):
        if dlg.targets.item(i).text() != "Susan":
            dlg.targets.item(i).setCheckState(dlg.targets.item(i).checkState().Unchecked)
    assert dlg.chosen_targets() == ["Susan"]
    dlg.start()
    with qtbot.waitSignal(dlg.batchFinished, timeout=30000) as sig:
        pass
    assert sig.args == ["done"] and dlg.progress.value() == 1000
    assert [p.name for p in assert_only_complete_libraries(tmp_path / "all", 4)] == ["test-signs-susan"]


def test_dialog_needs_an_output_folder(qtbot, small_library):
    dlg = BatchDialog(small_library, get_character("Joe"), "")
    qtbot.addWidget(dlg)
    dlg.start()
    assert dlg.state == "idle" and "output folder" in dlg.status.text()
