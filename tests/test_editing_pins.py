"""A pin made in the editor from a frame's key pair, saved and read back, keeps its contact
(the source's distance) on every target."""

import numpy as np
import pytest

from core.model.character import POINT_INDEX
from core.model.characters import bundled_names, get_character
from core.model.clip import load_clip
from core.editing import AddPin, EditError, open_document
from core.editing.pins import frame_key_pairs, pin_from_frame
from core.editing.save import save_clip
from core.model.kinematics import forward
from core.retarget import retarget

TARGETS = [n for n in bundled_names() if n != "Joe"]


def _dist(ch, dof, a, b):
    P = forward(ch, dof).points
    return np.linalg.norm(P[:, POINT_INDEX[a]] - P[:, POINT_INDEX[b]], axis=1)


def test_pin_from_the_frame_pair_keeps_its_contact_on_every_target(lib, joe, tmp_path):
    clip = lib.load("CHIN")
    res = retarget(clip, joe, get_character("Lisa"))
    f = int(np.argmin([min((r["d1"] for r in res.frame_info(i)["relations"]), default=9)
                       for i in range(clip.n_frames)]))          # the frame of contact
    doc = open_document(clip)
    pin = pin_from_frame(res.frame_info(f), f - 4, f + 4)
    assert (pin.a, pin.b) == frame_key_pairs(res.frame_info(f))[0] and "on" in pin.name
    doc.stack.push(AddPin(doc, pin))
    saved = load_clip(save_clip(doc, tmp_path / "chin-pinned"))
    assert saved.pins == [pin]
    src = _dist(joe, saved.dof, pin.a, pin.b)[pin.start:pin.end + 1]
    assert src.min() < 0.02                                         # a contact on the source
    for name in TARGETS:
        tgt = get_character(name)
        got = _dist(tgt, retarget(saved, joe, tgt).clip.dof, pin.a, pin.b)[pin.start:pin.end + 1]
        assert np.abs(got - src).max() < 1e-3, name


def test_no_pair_no_pin():
    with pytest.raises(EditError):
        pin_from_frame({"frame": 3, "relations": []}, 0, 5)
