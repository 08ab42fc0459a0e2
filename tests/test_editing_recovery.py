"""core.editing.recovery: write, list (only dead writers), restore as a modified document, discard."""

import json
import subprocess
import sys

import numpy as np

from conftest import sweep_clip
from core.model.clip import ContactPin
from core.editing import AddPin, SetKeys, SetPoint, open_document, recovery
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
