"""Fingerless and stub-finger layouts (issue 22 item 7): the contact the source shows is
the contact the engine keeps; and an arm near a locked shoulder axis does not flip.

Every hand-head and hand-hand word of the bundled library (30) is written from Joe's
motion (``tests/skeleton_generator.py``) on a fingerless layout -- CMU with cgspeed's stub
fingers (``LeftFingerBase`` / ``LeftHandIndex1`` ending at the knuckles, ``LThumb``, CMU
units), or Xsens MVN with the wrist's End Site at the middle fingertip -- imported with no
option and retargeted onto Lisa; a word's contact is kept when Lisa touches (the
evaluation's contact of that kind, :mod:`core.evaluation.contacts`) on at least half of
the frames where Joe touches in the original.  Measured (docs/bvh.md), on Lisa and
YuXin: CMU stubs 7 of 60 before (the stubs were taken for fingertips: a 7 cm hand, its
tips at the knuckles), Xsens End Site 28 of 60 (the hand aimed its knuckles, not its
fingertip, at the End Site); 45 of 60 after on both (23 of 30 on Lisa); 60 of 60 on the
Mixamo layout, which has fingers.
"""

from dataclasses import replace

import numpy as np
import pytest

from conftest import real_data_dir
from core.evaluation.contacts import CONTACT, KINDS, contact_pairs
from core.formats.bvh import reader as B
from core.formats.bvh.convert import clip_from_bvh
from core.model.characters import get_character
from core.model.kinematics import forward
from core.model.skeleton import DOF_INDEX
from core.retarget import retarget
from core.skeletons.character import FILE_LIMITS
from core.skeletons.solve import JOINT_AXES, decompose, local_from_dof
from skeleton_generator import SPECS, build

_SPEC = {s.name: s for s in SPECS}
LAYOUTS = {
    "cmu_stubs": replace(_SPEC["cmu"], unit="cmu", stubs=("{S}FingerBase", "{S}HandIndex1", "{s}Thumb")),
    "xsens_wrist_end_site": replace(_SPEC["xsens_chest"], unit="cm", hand_end="tip"),
}


def _touch(ch, dof, kind):
    """(N,) frames where ``ch`` has a contact of ``kind`` (the evaluation's pairs and threshold)."""
    a, b, k = contact_pairs(ch)
    sel = k == KINDS.index(kind)
    pts = forward(ch, dof).points
    d = np.linalg.norm(pts[:, a[sel]] - pts[:, b[sel]], axis=-1)
    return (d < CONTACT * ch.hand_length()).any(axis=1)


@pytest.mark.parametrize("layout", list(LAYOUTS))
def test_fingerless_layouts_keep_the_library_s_contacts(lib, tmp_path, layout):
    spec = LAYOUTS[layout]
    joe, lisa = get_character("Joe"), get_character("Lisa")
    kept, total, hands = 0, 0, []
    for gloss in lib.glosses():
        clip = lib.load(gloss)
        if clip.contact_class not in ("hand-head", "hand-hand"):
            continue
        truth = _touch(joe, clip.dof, clip.contact_class)
        bvh, _, _ = build(spec, joe, clip.dof)
        p = tmp_path / f"{gloss}.bvh"
        B.write_bvh(p, bvh, digits=9)
        src, sch, rep = clip_from_bvh(p)
        assert rep["skeleton"] == spec.name and rep["units"] == spec.unit
        hands.append(sch.hand_length())
        res = retarget(src, sch, lisa)
        got = _touch(lisa, res.clip.dof, clip.contact_class)
        total += 1
        kept += bool(truth.any() and (got & truth).sum() >= 0.5 * truth.sum())
    assert total == 30
    # CMU's stubs end at the knuckles: the hand is the template's from the stature (Joe's
    # 18.9 cm), not the 7 cm from the wrist to the stubs' ends; Xsens' End Site is the tip
    assert min(hands) > 0.15, hands
    assert kept >= 21, f"{kept} of {total} contacts kept"


def test_a_shoulder_near_its_locked_axis_takes_the_euler_solution_inside_the_limits():
    """Of the two Euler solutions of one shoulder rotation, the one nearer to the limits:
    samba_dancing's arm raised 91 deg sideways was decomposed as flexion -179, abduction
    89, rotation 179 (the principal solution) and clamped into a flipped arm, 170 deg off;
    the other solution, flexion 1, abduction 91, rotation -1, is 1 deg outside."""
    joe = get_character("Joe").limits                    # abduction up to 90 deg
    built = joe.copy()                                   # a character read from a file:
    for dof, lim in FILE_LIMITS.items():                 # up to 180 deg (the anatomy's)
        built[DOF_INDEX[dof]] = np.radians(lim)
    cases = [(joe, (1.3, 91.4, -1.0)), (built, (10.0, 120.0, -20.0)), (built, (-30.0, 150.0, 40.0)),
             (joe, (120.0, 60.0, 30.0)), (joe, (-50.0, 10.0, -80.0))]
    for s in "lr":
        joint = f"{s}_shoulder"
        ids = [i for i, _, _ in JOINT_AXES[joint]]
        for lim, want in cases:
            dof = np.zeros((1, lim.shape[0]))
            dof[0, ids] = np.radians(want)
            L = local_from_dof(joint, dof)
            vals, _ = decompose(L, joint, lim[ids])
            assert np.allclose(np.degrees(vals[0]), want, atol=1e-6), (want, np.degrees(vals[0]))
            old, _ = decompose(L, joint)                 # without limits: the principal one
            back = np.zeros_like(dof)
            back[:, ids] = old
            assert np.allclose(local_from_dof(joint, back), L, atol=1e-9)
    # the principal solution of the samba case lies half a turn away
    dof = np.zeros((1, joe.shape[0]))
    ids = [i for i, _, _ in JOINT_AXES["l_shoulder"]]
    dof[0, ids] = np.radians((1.3, 91.4, -1.0))
    old, _ = decompose(local_from_dof("l_shoulder", dof), "l_shoulder")
    assert abs(abs(np.degrees(old[0, 0])) - 178.7) < 1e-6


_REAL = real_data_dir()
SAMBA = _REAL / "real_bvh" / "alinen_bvh_python" / "samba_dancing.bvh" if _REAL else None


@pytest.mark.skipif(SAMBA is None or not SAMBA.exists(), reason="real BVH files not present (SIGNRETARGET_REAL_DATA)")
def test_samba_arms_with_the_limits():
    """The real samba take onto the character built from it, limits on: 32.1 / 170 deg
    mean / max (worst arm segment) before, 6.9 / 19.4 after (5.8 / 12 with the limits
    opened); 5.8 / 12 with the file character's limits widened to its motion."""
    from real_layouts import judge
    got = judge(SAMBA, wide=False)
    assert max(v[0] for v in got["arms"].values()) < 9.0, got["arms"]
    assert max(v[1] for v in got["arms"].values()) < 30.0, got["arms"]
