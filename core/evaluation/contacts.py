"""Every contact of the source, not the key pair: detection, distance error, orientation, shape, jitter, drift.

A *contact* is a pair of sensitive points closer than :data:`CONTACT` hand
lengths of the character (1.5 cm on Joe's 18.9 cm hand; the source's hand
for the source, the target's for the target).  Pairs considered
(:func:`contact_pairs`): every pair with a hand point except head-head, whose
rest distance exceeds twice the threshold (the tip and pad of one finger, or
neighbouring knuckles, always touch and carry nothing), in three kinds:
``hand-head``, ``hand-hand`` (a right and a left hand point) and
``finger-finger`` (two points of one hand: pinch, tips, pads).

Per clip, over all frames and pairs (:func:`contact_metrics`):

* true / false positives and false negatives of "in contact on the target"
  against "in contact on the source", per kind: precision, recall, F1;
* distance error |d_target - d_source| on the source's contacts, metres
  (reported in mm and in target hand lengths);
* palm normal and finger direction error: angle between the source's and
  the target's direction in the head frame, degrees, per hand and frame;
* hand shape error: |finger DOF difference|, degrees, on the frames where
  that hand has no source contact (no contact asks the engine to change it);
* world jitter: peak acceleration of the wrists and fingertips, m/s^2
  (second difference x fps^2);
* body drift: when the source clip has root motion, the largest distance
  between the target's root translation and the source's scaled by the
  statures, metres (a target without root motion drifts by all of it).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..model.character import HAND_SET, HEAD_SET, POINT_INDEX
from ..model.kinematics import rest_points
from ..model.skeleton import JOINT_INDEX, hand_dofs
from .kernels import pair_distances as _distances
from .kernels import relative_direction

#: contact threshold, hand lengths (1.5 cm on Joe)
CONTACT = 0.015 / 0.1893
KINDS = ("hand-head", "hand-hand", "finger-finger")
_FINGERS = np.array([0.0, -1.0, 0.0])
_PALM = {"l": np.array([-1.0, 0.0, 0.0]), "r": np.array([1.0, 0.0, 0.0])}
_TIPS = [POINT_INDEX[f"{s}_carpal_distal_phalanx_{k}_tip"] for s in "lr" for k in range(1, 6)]
_SHAPE = {s: np.array(hand_dofs(s)) for s in "lr"}


def _kind(i, j) -> int:
    head = set(HEAD_SET.tolist())
    if i in head or j in head:
        return 0
    same = (i in set(HAND_SET["l"].tolist())) == (j in set(HAND_SET["l"].tolist()))
    return 2 if same else 1


@lru_cache(maxsize=16)
def _pairs_cached(key, threshold):
    rest = np.asarray(key[1]).reshape(-1, 3)
    head = set(HEAD_SET.tolist())
    a, b, k = [], [], []
    for i in range(rest.shape[0]):
        for j in range(i + 1, rest.shape[0]):
            if i in head and j in head:
                continue
            if np.linalg.norm(rest[i] - rest[j]) <= 2.0 * threshold:
                continue
            a.append(i), b.append(j), k.append(_kind(i, j))
    return np.array(a), np.array(b), np.array(k)


def contact_pairs(character):
    """(a, b, kind) index arrays of the pairs considered on ``character`` (kind indexes :data:`KINDS`)."""
    rest = rest_points(character)
    thr = CONTACT * character.hand_length()
    return _pairs_cached((character.name, tuple(np.round(rest, 9).ravel())), thr)


def _directions(pose) -> np.ndarray:
    """(N, 2 hands (r, l), 2 (fingers, palm), 3) unit directions in the head frame."""
    Rh = pose.rotations[:, JOINT_INDEX["skullbase"]]
    out = []
    for side in ("r", "l"):
        Rw = pose.rotations[:, JOINT_INDEX[f"{side}_wrist"]]
        out.append([relative_direction(Rh, Rw, loc) for loc in (_FINGERS, _PALM[side])])
    return np.array(out).transpose(2, 0, 1, 3)


def _angle_deg(u, v):
    return np.degrees(np.arccos(np.clip(np.sum(u * v, axis=-1), -1.0, 1.0)))


def peak_acceleration(pose, fps) -> float:
    """Peak acceleration of the wrists and fingertips, m/s^2 (0 for clips under 3 frames)."""
    x = np.concatenate([pose.positions[:, [JOINT_INDEX["l_wrist"], JOINT_INDEX["r_wrist"]]],
                        pose.points[:, _TIPS]], axis=1)
    if x.shape[0] < 3:
        return 0.0
    return float(np.linalg.norm(np.diff(x, n=2, axis=0), axis=-1).max() * fps * fps)


def _stature(character) -> float:
    return float(rest_points(character)[POINT_INDEX["skull_vertex_pt"]][1])


def body_drift(source_clip, source, target_clip, target):
    """Largest root translation error against the source's scaled by statures, metres; None without root motion."""
    if source_clip.root is None:
        return None
    s = source_clip.root[:, :3] - source_clip.root[:1, :3]
    t = np.zeros_like(s) if target_clip.root is None else target_clip.root[:, :3] - target_clip.root[:1, :3]
    return float(np.linalg.norm(t - s * (_stature(target) / _stature(source)), axis=-1).max())


def source_contacts(source_clip, ps, source, pairs=None, hand_length=None) -> dict:
    """What :func:`contact_metrics` needs of the source side, computed once per clip and
    reused for every target: which pairs touch (``ins``, (N, P) bool packed 8 to a byte
    along P, :func:`numpy.packbits`), their distances there, the hand directions and the
    peak acceleration (no pose is kept).  ``pairs``
    (:func:`contact_pairs`) and ``hand_length`` of ``source``, when the caller has them."""
    a, b, kind = pairs if pairs is not None else contact_pairs(source)
    ds = _distances(ps.points, a, b)
    ins = ds < CONTACT * (hand_length if hand_length is not None else source.hand_length())
    return {"pairs": (a, b, kind), "ins": np.packbits(ins, axis=1), "ds_in": ds[ins],
            "directions": _directions(ps),
            "peak_acceleration": peak_acceleration(ps, source_clip.fps)}


def contact_metrics(source_clip, ps, source, target_clip, pt, target) -> dict:
    """Arrays and counts of every-contact metrics of one clip (poses ``ps``/``pt`` from ``forward``)."""
    return contacts_against(source_contacts(source_clip, ps, source), source_clip, source,
                            target_clip, pt, target)


def contacts_against(src, source_clip, source, target_clip, pt, target, hand_length=None) -> dict:
    """:func:`contact_metrics` from the source side ``src`` (:func:`source_contacts`);
    ``hand_length``: the target's (metres), when the caller has it."""
    a, b, kind = src["pairs"]
    ins = np.unpackbits(src["ins"], axis=1, count=a.shape[0]).astype(bool)
    hl = hand_length if hand_length is not None else target.hand_length()
    dt = _distances(pt.points, a, b)
    intg = dt < CONTACT * hl
    counts = {}
    for k, name in enumerate(KINDS):
        sel = kind == k
        s, t = ins[:, sel], intg[:, sel]
        counts[name] = (int((s & t).sum()), int((~s & t).sum()), int((s & ~t).sum()))
    err = np.abs(dt[ins] - src["ds_in"])
    ang = _angle_deg(src["directions"], _directions(pt))          # (N, 2, 2)
    shape = []
    for h, side in enumerate(("r", "l")):
        hand = np.isin(a, HAND_SET[side]) | np.isin(b, HAND_SET[side])
        free = ~ins[:, hand].any(axis=1)
        d = np.abs(target_clip.dof[free][:, _SHAPE[side]] - source_clip.dof[free][:, _SHAPE[side]])
        shape.append(np.degrees(d).ravel())
    return {"counts": counts, "distance_error_m": err,
            "distance_error_hl": err / hl,
            "finger_direction_deg": ang[:, :, 0].ravel(), "palm_normal_deg": ang[:, :, 1].ravel(),
            "hand_shape_free_deg": np.concatenate(shape),
            "peak_acceleration": peak_acceleration(pt, target_clip.fps),
            "source_peak_acceleration": src["peak_acceleration"],
            "body_drift_m": body_drift(source_clip, source, target_clip, target),
            "contact_frames": int(ins.any(axis=1).sum())}


def prf(tp: int, fp: int, fn: int) -> dict:
    """Precision, recall and F1 (None where undefined: no contacts on either side)."""
    p = tp / (tp + fp) if tp + fp else None
    r = tp / (tp + fn) if tp + fn else None
    f = 2 * tp / (2 * tp + fp + fn) if tp + fp + fn else None
    return {"tp": tp, "fp": fp, "fn": fn, "precision": p, "recall": r, "f1": f}
