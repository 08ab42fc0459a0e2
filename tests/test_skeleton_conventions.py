"""The same motion written on the skeletons of eleven conventions (and one anonymous tree):
each imports to the same wrists and fingertips (0.1 mm), each retargets to each keeping the
fingertip-to-fingertip contact (the two fingertips come from the skeleton, so the imported
source touches within 0.1 mm, and every retargeted result within 1 mm)."""

from dataclasses import replace

import numpy as np
import pytest

from core.formats.bvh import reader as B
from core.formats.bvh.convert import clip_from_bvh
from core.model.character import POINT_INDEX
from core.model.characters import bundled_names, get_character
from core.model.kinematics import forward
from core.retarget import retarget
from core.model.skeleton import JOINT_INDEX
from core.model.root import apply_root
from skeleton_generator import SPECS, _axes, build

SIGN = "HUMAN"                # the two index fingertips touch on frames 16..22
TIPS = ("r_carpal_distal_phalanx_2_tip", "l_carpal_distal_phalanx_2_tip")
FRAMES = slice(12, 28)
CONTACT = slice(4, 11)        # frames 16..22 inside FRAMES
TOL = 1e-4                    # 0.1 mm


def _walk(n):
    """Pelvis walks 0.3 m forward, bobs 1 cm and turns 40 degrees about the vertical."""
    s = np.linspace(0.0, 1.0, n)
    root = np.zeros((n, 6))
    root[:, 2] = 0.3 * s
    root[:, 1] = 0.01 * np.sin(2 * np.pi * s)
    root[:, 4] = np.radians(40.0) * s
    return root


@pytest.fixture(scope="module")
def generated(lib, tmp_path_factory):
    """spec name -> (path, character, original joint positions, original points)."""
    folder = tmp_path_factory.mktemp("conventions")
    src = lib.load(SIGN)
    src = src.copy(dof=src.dof[FRAMES])
    joe = get_character("Joe")
    names = bundled_names()
    out = {}
    # the last: the Mixamo tree with meaningless names, arms hanging and elbows bent (palms in)
    for k, spec in enumerate(SPECS + [replace(SPECS[0], rest={"elbow_flexion": 20.0})]):
        ch = get_character(names[k % len(names)])
        dof = src.dof if ch.name == "Joe" else retarget(src, joe, ch).clip.dof
        bvh, Y, P = build(spec, ch, dof, _walk(dof.shape[0]))
        key = spec.name if k < len(SPECS) else "structure"
        if key == "structure":  # the Mixamo tree with meaningless names
            for i, j in enumerate(bvh.joints):
                j.name = f"bone{i:02d}"
        path = folder / f"{key}.bvh"
        B.write_bvh(path, bvh, digits=12)
        out[key] = (path, ch, Y, P, spec)
    return out


@pytest.fixture(scope="module")
def imported(generated):
    return {k: clip_from_bvh(v[0]) for k, v in generated.items()}


KEYS = [s.name for s in SPECS] + ["structure"]


def test_generated_files_reproduce_the_motion(generated):
    """The generator itself: the file's own forward kinematics is our character's motion."""
    for key, (path, ch, Y, P, spec) in generated.items():
        if key == "structure":
            continue
        b = B.read_bvh(path)
        w = b.world(B.UNITS[spec.unit])
        hand = next(i for i, j in enumerate(b.joints) if j.name.endswith(spec.arm[2].format(S=spec.sides["r"])))
        C = _axes(spec)
        assert np.abs(w.positions[:, hand] @ C.T - Y[:, JOINT_INDEX["r_wrist"]]).max() < 1e-9, key


@pytest.mark.parametrize("key", KEYS)
def test_import_gives_the_same_wrists_and_fingertips(generated, imported, key):
    path, ch, Y, P, spec = generated[key]
    clip, ich, rep = imported[key]
    assert rep["skeleton"] == key
    assert rep["units"] == spec.unit and rep["units_source"] == "inferred"
    assert rep["axes"] == {"up": spec.up, "forward": spec.forward}
    assert rep["max_clamped_deg"] < 1e-3
    pose = forward(ich, clip.dof)
    off = ich.offsets[0]
    Yi = apply_root(clip.root, pose.positions, off) - off
    Pi = apply_root(clip.root, pose.points, off) - off
    Yo, Po = Y - Y[0, 0], P - Y[0, 0]
    worst = {}
    for s in "lr":
        j = JOINT_INDEX[f"{s}_wrist"]
        worst[f"{s}_wrist"] = np.linalg.norm(Yi[:, j] - Yo[:, j], axis=1).max()
        if spec.finger:
            for k in range(1, 6):
                p = POINT_INDEX[f"{s}_carpal_distal_phalanx_{k}_tip"]
                worst[f"{s}_tip{k}"] = np.linalg.norm(Pi[:, p] - Po[:, p], axis=1).max()
    assert max(worst.values()) <= TOL, {k: f"{v * 1000:.4f} mm" for k, v in worst.items() if v > TOL}


def _contact(ch, dof):
    """Distance (m) between the two index fingertips on the contact frames."""
    pts = forward(ch, dof).points
    return np.linalg.norm(pts[:, POINT_INDEX[TIPS[0]]] - pts[:, POINT_INDEX[TIPS[1]]], axis=1)[CONTACT]


def test_retargeting_each_to_each_keeps_the_fingertip_contact(imported):
    worst = {}
    for a, (clip_a, ch_a, _) in imported.items():
        if "r_index3" not in (imported[a][2].get("mapped") or {}):
            continue
        src = _contact(ch_a, clip_a.dof)
        for b, (_, ch_b, _) in imported.items():
            if b == a:
                continue
            res = retarget(clip_a, ch_a, ch_b)
            worst[(a, b)] = (float(src.max()), float(_contact(ch_b, res.clip.dof).max()))
    assert len(worst) >= 9 * 10
    bad = {k: v for k, v in worst.items() if v[0] > 1e-4 or v[1] > 1e-3}
    assert not bad, bad


@pytest.mark.parametrize("key", ["mixamo", "vrm"])
def test_eye_and_jaw_joints_place_the_face_points(generated, imported, key):
    """Eye joints give the eye points (12 mm in front), a jaw bone the chin; the rest of the
    face moves with the eyes."""
    _, ch, _, _, spec = generated[key]
    _, ich, _ = imported[key]
    for p in ("l_eye_pt", "r_eye_pt") + (("menton_pt",) if spec.jaw else ()):
        i = POINT_INDEX[p]
        assert np.abs(ich.point_offset[i] - ch.point_offset[i]).max() < 1e-9, p
    nose = POINT_INDEX["pronasale_pt"]
    assert np.linalg.norm(ich.point_offset[nose] - ch.point_offset[nose]) < 0.01


@pytest.mark.parametrize("key, summary", [("mixamo", "T-pose, palms down"), ("hanim", "T-pose, palms forward"),
                                          ("rigify", "A-pose, palms down"),
                                          ("structure", "arms down, palms in")])
def test_the_rest_pose_is_named(generated, key, summary):
    from core.skeletons.model import import_skeleton
    from core.skeletons.rest import rest_pose
    assert rest_pose(import_skeleton(B.read_bvh(generated[key][0])))["summary"] == summary
