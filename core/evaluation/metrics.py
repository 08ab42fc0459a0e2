"""Contact metrics of a clip on a target character against its source clip.

Key pairs are those of the engine (:func:`core.retarget.analysis.analyse`):
for each relation -- ``hands`` (right x left hand points), ``r-head``,
``l-head`` -- the closest pair of sensitive points in the *source* frame.  A
relation is *active* in a frame when the source d1 is at most ``influence``
source hand lengths (default :data:`DEFAULT_INFLUENCE` = 0.3, the engine's
full-weight distance ``RetargetSettings.full``: the frames whose key vector
the engine promises to preserve).  On active frames:

* ``key_error_mm``: |(t_a - t_b) - (s_a - s_b)| for the source key pair (a, b),
  source points s on the source character, target points t on the target, mm;
* ``same_pair``: whether (a, b) is still the closest pair of that relation on
  the target.

On every frame:

* ``head_penetration_mm``: deepest hand point inside the head ellipsoid
  (``Character.body['head']`` in the skullbase frame), measured along the ray
  from the ellipsoid centre (depth = |x| (1/s - 1), s the ellipsoid radius
  ratio), for the target and for the source (sensitive points lie on or just
  under the head surface, so a touching source is not exactly 0);
* ``hand_penetration_mm``: deepest point of one hand inside the other hand's
  palm, the palm approximated as a box in the wrist frame (palm length x width
  x thickness from ``body['palm']``); fingers are not modelled;
* ``hand_shape_deg``: largest |finger DOF difference| target - source, degrees;
* ``limit_violations``: (frame, DOF) pairs outside the target's joint limits;
* ``jitter``: peak joint angular acceleration of the arm DOF, rad/s^2
  (second difference x fps^2), for target and source;
* ``probe_penetration_mm``: per volume (``head``, ``torso``) the deepest
  hand point or finger-segment sample inside it (:mod:`core.model.volumes`), target
  and source;
* ``contacts``: every contact of the source, not only the key pairs
  (:func:`core.evaluation.contacts.contact_metrics`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.character import HAND_SET, ellipsoid_depth, head_ellipsoid
from ..model.kinematics import forward, limit_violations
from ..retarget.analysis import RELATIONS, analyse
from ..retarget.api import RetargetSettings
from ..model.skeleton import JOINT_INDEX, arm_dofs, hand_dofs
from .contacts import contact_pairs, contacts_against, source_contacts
from .features import relation_units
from .kernels import to_frame
from ..model.volumes import torso_box
from .penetration import penetration

#: default activity threshold, source hand lengths (the engine's full-weight distance)
DEFAULT_INFLUENCE = RetargetSettings().full

_HAND_DOF = np.array(hand_dofs("l") + hand_dofs("r"))
_ARM_DOF = np.array([i for i in arm_dofs("l") + arm_dofs("r") if i not in set(_HAND_DOF.tolist())])


@dataclass
class ClipMetrics:
    """Per-frame metrics of one target clip; arrays over N frames, relations in ``RELATIONS`` order."""

    gloss: str
    target: str
    active: np.ndarray              # (N, 3) bool
    key_error_mm: np.ndarray        # (N, 3) NaN where inactive
    same_pair: np.ndarray           # (N, 3) bool, True where inactive
    head_penetration_mm: np.ndarray         # (N,)
    source_head_penetration_mm: np.ndarray  # (N,)
    hand_penetration_mm: np.ndarray         # (N,)
    source_hand_penetration_mm: np.ndarray  # (N,)
    hand_shape_deg: np.ndarray      # (N,)
    limit_violations: int
    jitter: float                   # rad/s^2
    source_jitter: float
    probe_penetration_mm: dict      # {"head": (N,), "torso": (N,)}
    source_probe_penetration_mm: dict
    contacts: dict                  # see core.evaluation.contacts.contact_metrics

    @property
    def errors(self) -> np.ndarray:
        """Key-vector errors (mm) of all active (frame, relation) pairs."""
        return self.key_error_mm[self.active]

    def summary(self) -> dict:
        e = self.errors
        act = self.active
        return {
            "gloss": self.gloss, "target": self.target, "frames": int(self.active.shape[0]),
            "contact_frames": int(act.any(axis=1).sum()),
            "key_error_median_mm": _stat(e, 50), "key_error_p95_mm": _stat(e, 95),
            "key_error_max_mm": float(e.max()) if e.size else None,
            "same_pair_share": float(self.same_pair[act].mean()) if act.any() else None,
            "head_penetration_max_mm": float(self.head_penetration_mm.max()),
            "source_head_penetration_max_mm": float(self.source_head_penetration_mm.max()),
            "hand_penetration_max_mm": float(self.hand_penetration_mm.max()),
            "source_hand_penetration_max_mm": float(self.source_hand_penetration_mm.max()),
            "hand_shape_max_deg": float(self.hand_shape_deg.max()),
            "limit_violations": int(self.limit_violations),
            "jitter_rad_s2": float(self.jitter), "source_jitter_rad_s2": float(self.source_jitter),
        }


def _stat(a, q):
    return float(np.percentile(a, q)) if a.size else None


def head_penetration(character, pose) -> np.ndarray:
    """(N,) deepest hand point inside the head ellipsoid, metres (0 when none is inside)."""
    c, R, radii = head_ellipsoid(character, pose)
    hands = np.concatenate([HAND_SET["l"], HAND_SET["r"]])
    x = to_frame(R, pose.points[:, hands], c)   # head frame
    return ellipsoid_depth(x, radii).max(axis=1)


def hand_penetration(character, pose) -> np.ndarray:
    """(N,) deepest point of either hand inside the other hand's palm box, metres."""
    palm = character.body["palm"]
    L, W, T = float(palm["length"]), float(palm["width"]), float(palm["thickness"])
    half = np.array([T / 2.0, L / 2.0, W / 2.0])
    centre = np.array([0.0, -0.55 * L, 0.0])
    out = np.zeros(pose.points.shape[0])
    for box, other in (("l", "r"), ("r", "l")):
        j = JOINT_INDEX[f"{box}_wrist"]
        x = to_frame(pose.rotations[:, j], pose.points[:, HAND_SET[other]], pose.positions[:, j]) - centre
        inside = half - np.abs(x)                                 # (N, 22, 3)
        depth = np.where(np.all(inside > 0, axis=-1), inside.min(axis=-1), 0.0)
        out = np.maximum(out, depth.max(axis=1))
    return out


def jitter(dof, fps) -> float:
    """Peak angular acceleration of the arm DOF, rad/s^2 (0 for clips under 3 frames)."""
    q = np.asarray(dof)[:, _ARM_DOF]
    if q.shape[0] < 3:
        return 0.0
    return float(np.abs(np.diff(q, n=2, axis=0)).max() * fps * fps)


@dataclass(frozen=True)
class Constants:
    """What the metrics and the recognizer's features need of a character that no pose
    changes, computed once per character (:func:`constants`) instead of once per clip."""

    hand_length: float       # metres
    torso: tuple             # (centre, half extents) of volumes.torso_box, metres
    units: np.ndarray        # features.relation_units (3,), metres
    pairs: tuple             # contacts.contact_pairs


def constants(character) -> Constants:
    return Constants(hand_length=character.hand_length(), torso=torso_box(character),
                     units=relation_units(character), pairs=contact_pairs(character))


@dataclass
class SourceSide:
    """What :func:`clip_metrics` needs of a source clip on its character, computed once per
    clip (:func:`source_side`) and reused for every target; compact (no poses kept)."""

    n: int
    influence: float
    key: dict                       # relation -> (key_a, key_b, active (N,) bool, key vector (N, 3))
    head_penetration: np.ndarray    # (N,) metres
    hand_penetration: np.ndarray
    probe_penetration: dict         # volume -> (N,) metres
    jitter: float
    contacts: dict                  # core.evaluation.contacts.source_contacts


def source_side(source_clip, source, influence: float = DEFAULT_INFLUENCE,
                const: Constants | None = None) -> SourceSide:
    """The source side of :func:`clip_metrics` for ``source_clip`` on ``source``
    (``const``: :func:`constants` of ``source``, when the caller has them)."""
    if not np.isfinite(influence) or influence < 0:
        raise ValueError(f"influence must be a non-negative number, got {influence!r}")
    const = const or constants(source)
    ps = forward(source, source_clip.dof)
    h = const.hand_length
    tracks = analyse(ps.points, h, influence=max(influence, 1e-9), full=0.0)
    i = np.arange(source_clip.n_frames)
    key = {rel: (t.key_a, t.key_b, t.d1 <= influence * h, ps.points[i, t.key_a] - ps.points[i, t.key_b])
           for rel, t in tracks.items() if rel in RELATIONS}
    return SourceSide(n=source_clip.n_frames, influence=influence, key=key,
                      head_penetration=head_penetration(source, ps), hand_penetration=hand_penetration(source, ps),
                      probe_penetration=penetration(source, ps, const.torso),
                      jitter=jitter(source_clip.dof, source_clip.fps),
                      contacts=source_contacts(source_clip, ps, source, const.pairs, h))


def clip_metrics(source_clip, source, target_clip, target, influence: float = DEFAULT_INFLUENCE,
                 src: SourceSide | None = None, pose=None, tracks=None,
                 const: Constants | None = None) -> ClipMetrics:
    """Metrics of ``target_clip`` on character ``target`` against ``source_clip`` on ``source``.

    The clips must have the same number of frames.  ``influence`` is the
    activity threshold in source hand lengths.  ``src``: the source side
    (:func:`source_side` of the same clip, character and influence), when the
    caller measures the clip on several targets.  ``pose`` and ``tracks``: the target
    clip's ``forward`` and ``analyse`` (any influence), when the caller has them;
    ``const``: :func:`constants` of ``target``, when the caller measures many clips on it.
    """
    if source_clip.n_frames != target_clip.n_frames:
        raise ValueError(f"clips differ in length ({source_clip.n_frames} vs {target_clip.n_frames} frames)")
    src = src if src is not None else source_side(source_clip, source, influence)
    const = const or constants(target)
    pt = pose if pose is not None else forward(target, target_clip.dof)
    n = source_clip.n_frames
    tracks_t = tracks if tracks is not None else analyse(pt.points, const.hand_length)
    i = np.arange(n)
    active = np.zeros((n, 3), bool)
    err = np.full((n, 3), np.nan)
    same = np.ones((n, 3), bool)
    for k, rel in enumerate(RELATIONS):
        ka, kb, act, vs = src.key[rel]
        t = tracks_t[rel]
        vt = pt.points[i, ka] - pt.points[i, kb]
        active[:, k] = act
        err[act, k] = np.linalg.norm(vt - vs, axis=-1)[act] * 1000.0
        same[act, k] = ((t.key_a == ka) & (t.key_b == kb))[act]
    dshape = np.abs(target_clip.dof[:, _HAND_DOF] - source_clip.dof[:, _HAND_DOF]).max(axis=1)
    return ClipMetrics(
        gloss=source_clip.gloss, target=target.name, active=active, key_error_mm=err, same_pair=same,
        head_penetration_mm=head_penetration(target, pt) * 1000.0,
        source_head_penetration_mm=src.head_penetration * 1000.0,
        hand_penetration_mm=hand_penetration(target, pt) * 1000.0,
        source_hand_penetration_mm=src.hand_penetration * 1000.0,
        hand_shape_deg=np.degrees(dshape),
        limit_violations=int(limit_violations(target, target_clip.dof).sum()),
        jitter=jitter(target_clip.dof, target_clip.fps), source_jitter=src.jitter,
        probe_penetration_mm={k: v * 1000.0 for k, v in penetration(target, pt, const.torso).items()},
        source_probe_penetration_mm={k: v * 1000.0 for k, v in src.probe_penetration.items()},
        contacts=contacts_against(src.contacts, source_clip, source, target_clip, pt, target,
                                  const.hand_length))
