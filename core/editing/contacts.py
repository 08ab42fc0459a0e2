"""The source's contacts through a cleanup: which frames touch, how far apart, and a hold.

A contact is a pair of sensitive points closer than :data:`CONTACT` hand lengths on a
frame, a hand on the other hand or on the head (the engine's rule,
:func:`core.retarget.contacts.source_contacts`, without the fingertip pinches of one hand,
which a relaxed hand makes on every frame).  A low-pass filter rounds off the approach to a
contact and moves the points apart on the very frames that carry the meaning (a 6 Hz
low-pass moved the EYE contact of the raw capture from 0.0 to 0.6 cm).  The hold keeps
them: on a contact frame every DOF of the joints between the two points and the root
takes its value from before the smoothing (so the two points, and their distance, are
as before), ramping back to the smoothed value over :data:`RAMP_S` on either side --
a pin-like hold, without running the IK.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.character import POINT_NAMES, point_label
from ..model.kinematics import forward
from ..model.skeleton import JOINT_DOFS, JOINT_NAMES, N_DOF, PARENT

#: a pair of points this close (source hand lengths) is a contact (RetargetSettings.contact)
CONTACT = 0.08
#: the hold ramps back to the filtered motion over this long on either side (seconds)
RAMP_S = 0.1


@dataclass
class ContactRows:
    """Contact rows of a clip: frame, points a and b (indices of the 55), distance (m)."""

    frame: np.ndarray
    a: np.ndarray
    b: np.ndarray
    d: np.ndarray

    @property
    def size(self) -> int:
        return int(self.frame.size)


def _points(clip, character) -> tuple:
    """Sensitive points (N, 55, 3) of ``clip`` on ``character`` and which frames are finite."""
    dof = np.asarray(clip.dof, dtype=np.float64)
    ok = np.all(np.isfinite(dof), axis=1)
    pts = forward(character, np.where(ok[:, None], dof, 0.0)).points
    return pts, ok


def contact_rows(clip, character, contact: float = CONTACT) -> ContactRows:
    """The source's contacts of ``clip`` on ``character`` (frames with a gap are left out)."""
    from ..retarget.contacts import source_contacts
    pts, ok = _points(clip, character)
    c = source_contacts(pts, character.hand_length(), contact, pinches=False)
    keep = ok[c.frame]
    return ContactRows(c.frame[keep].astype(np.int64), c.a[keep].astype(np.int64),
                       c.b[keep].astype(np.int64), c.d[keep].astype(np.float64))


def distances(clip, character, frames, a, b) -> np.ndarray:
    """Distances (m) between points ``a`` and ``b`` on ``frames`` of ``clip``."""
    pts, _ok = _points(clip, character)
    frames = np.asarray(frames, dtype=np.int64)
    return np.linalg.norm(pts[frames, a] - pts[frames, b], axis=-1)


def _chain_dofs(joint: int) -> list:
    out, j = [], int(joint)
    while j >= 0:
        out += JOINT_DOFS[JOINT_NAMES[j]]
        j = int(PARENT[j])
    return out


def hold_weights(n_frames: int, rows: ContactRows, character, fps: float,
                 ramp_s: float = RAMP_S) -> np.ndarray:
    """(n_frames, N_DOF) weights of the hold: 1 on the DOF chains of each contact's two
    points on its frames, falling linearly to 0 over ``ramp_s`` either side."""
    w = np.zeros((n_frames, N_DOF))
    if rows.size == 0:
        return w
    pj = character.point_joint
    chains = {}
    for p in np.unique(np.concatenate([rows.a, rows.b])):
        chains[int(p)] = _chain_dofs(pj[p]) if p < len(POINT_NAMES) else []
    for f, a, b in zip(rows.frame, rows.a, rows.b):
        w[f, chains[int(a)] + chains[int(b)]] = 1.0
    r = max(int(round(ramp_s * fps)), 1)
    out = w.copy()
    for k in range(1, r + 1):
        fall = 1.0 - k / (r + 1)
        out[k:] = np.maximum(out[k:], fall * w[:-k])
        out[:-k] = np.maximum(out[:-k], fall * w[k:])
    return out


def hold(reference, filtered, weights: np.ndarray):
    """``filtered`` with ``reference``'s DOF values blended in by ``weights`` (both clips
    on the same frames); root motion is left as filtered (it moves both points alike)."""
    out = filtered.copy()
    ref = np.asarray(reference.dof, dtype=np.float64)
    w = np.where(np.isfinite(ref), weights, 0.0)
    out.dof = w * np.nan_to_num(ref) + (1.0 - w) * filtered.dof
    return out


@dataclass
class ContactChange:
    """Contact distances before and after a cleanup, on the frames that have contacts.

    ``frames``: contact frames (of the input); ``rows``: contact rows (pairs x frames);
    ``before_cm``/``after_cm``: mean distance, centimetres; ``before_max_cm``/
    ``after_max_cm``: the largest; ``worst``: (pair label, before cm, after cm) of the row
    that moved apart the most."""

    frames: int = 0
    rows: int = 0
    before_cm: float = 0.0
    after_cm: float = 0.0
    before_max_cm: float = 0.0
    after_max_cm: float = 0.0
    worst: tuple = ("", 0.0, 0.0)

    def line(self) -> str:
        if not self.rows:
            return "contacts: none in the source"
        label, b, a = self.worst
        return (f"contacts on {self.frames} frames: {self.before_cm:.2f} cm before, "
                f"{self.after_cm:.2f} cm after (mean); most moved: {label} "
                f"{b:.2f} -> {a:.2f} cm")


def pair_label(a: int, b: int) -> str:
    return f"{point_label(POINT_NAMES[a])} - {point_label(POINT_NAMES[b])}"


def compare(before, after, after_x, character, contact: float = CONTACT) -> ContactChange:
    """The contacts of ``before`` and their distances in ``after`` (whose frame ``j`` falls
    on ``after_x[j]`` of ``before``: each contact frame is compared with the nearest frame
    of ``after`` within half a frame; frames trimmed off are left out)."""
    rows = contact_rows(before, character, contact)
    if rows.size == 0 or after.n_frames == 0:
        return ContactChange()
    after_x = np.asarray(after_x, dtype=np.float64)
    j = np.clip(np.searchsorted(after_x, rows.frame), 0, after.n_frames - 1)
    jm = np.clip(j - 1, 0, after.n_frames - 1)
    j = np.where(np.abs(after_x[jm] - rows.frame) < np.abs(after_x[j] - rows.frame), jm, j)
    covered = np.abs(after_x[j] - rows.frame) <= 0.5 + 1e-9
    if not np.any(covered):
        return ContactChange()
    f, a, b, db, j = rows.frame[covered], rows.a[covered], rows.b[covered], rows.d[covered], j[covered]
    da = distances(after, character, j, a, b)
    da = np.where(np.isfinite(da), da, np.inf)
    k = int(np.argmax(da - db))
    cm = 100.0
    return ContactChange(int(np.unique(f).size), int(f.size), cm * float(db.mean()),
                         cm * float(np.mean(np.where(np.isfinite(da), da, db))),
                         cm * float(db.max()), cm * float(np.max(np.where(np.isfinite(da), da, db))),
                         (pair_label(int(a[k]), int(b[k])), cm * float(db[k]), cm * float(da[k])))
