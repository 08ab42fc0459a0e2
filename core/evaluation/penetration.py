"""How deep the hand probes of a pose enter the target's body volumes: the measurement
the evaluation and the authoring checks make, on the geometry of :mod:`core.model.volumes`
(compiled frame changes, :func:`.kernels.to_frame`)."""

from __future__ import annotations

from ..model.character import ellipsoid_depth, head_ellipsoid
from ..model.skeleton import JOINT_INDEX
from ..model.volumes import hand_probes, rounded_box_depth, torso_box
from .kernels import to_frame


def penetration(character, pose, torso=None) -> dict:
    """{'head': (N,), 'torso': (N,)} deepest probe inside each volume, metres (0 when none is);
    ``torso``: :func:`torso_box` of ``character`` when the caller has it."""
    x = hand_probes(pose)
    c, R, radii = head_ellipsoid(character, pose)
    head = ellipsoid_depth(to_frame(R, x, c), radii).max(axis=1)
    centre, half = torso if torso is not None else torso_box(character)
    j = JOINT_INDEX["vl1"]
    local = to_frame(pose.rotations[:, j], x, pose.positions[:, j]) - centre
    return {"head": head, "torso": rounded_box_depth(local, half).max(axis=1)}


__all__ = ["penetration"]
