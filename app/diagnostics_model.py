"""Qt-free reading of retargeting diagnostics (``RetargetResult.frame_info``).

The engine reports per frame a list of relations (dicts with the relation
name, the key pair and its distance ``d1``, the secondary pair(s) and ``d2``,
and a weight) and per arm side ``"l"``/``"r"``: ``G``, ``G_terms`` (three
terms), ``key_error`` (metres), ``unreachable`` and ``clamped`` flags.  The
engine's d1 belongs to the frame a pair was taken from, which the temporal
ramp may borrow from a nearby frame (``held_from``); the panel therefore shows
each frame's own distances, computed here from forward kinematics.  These
helpers accept the few spellings a pair can take (``key``/``key_pair``, a pair
or a list of pairs) so the panel does not break on small format changes.
"""

from __future__ import annotations

import numpy as np

from core.model.character import POINT_INDEX

SIDES = {"l": "left arm", "r": "right arm"}
TERMS = ("alpha", "beta", "gamma")


def _pairs(v) -> list[tuple[str, str]]:
    """Normalise a pair value: ``[a, b]``, ``(a, b)`` or a list of those."""
    if isinstance(v, (list, tuple)) and len(v) == 2 and all(isinstance(x, str) for x in v):
        return [(v[0], v[1])]
    if isinstance(v, (list, tuple)):
        return [p for x in v for p in _pairs(x)]
    if isinstance(v, dict) and "a" in v and "b" in v:
        return [(str(v["a"]), str(v["b"]))]
    return []


def _first(d: dict, *keys, default=None):
    for k in keys:
        if k in d and d[k] is not None:
            return d[k]
    return default


def _num(v):
    try:
        x = float(v[0] if isinstance(v, (list, tuple)) and v else v)
    except (TypeError, ValueError):
        return None
    return x if np.isfinite(x) else None


def relations(info: dict) -> list[dict]:
    """Relations of one frame as dicts: relation, key, d1, secondary, d2, weight."""
    out = []
    for r in info.get("relations") or []:
        if not isinstance(r, dict):
            continue
        out.append({
            "relation": str(_first(r, "relation", "name", "kind", default="")),
            "key": _pairs(_first(r, "key", "key_pair", "key_pairs", default=[])),
            "d1": _num(_first(r, "d1", "key_distance")),
            "secondary": _pairs(_first(r, "secondary", "secondary_pair", "secondary_pairs", default=[])),
            "d2": _num(_first(r, "d2", "secondary_distance")),
            "weight": _num(r.get("weight")),
            "held_from": _held(r.get("held_from")),
        })
    return out


def _held(v):
    """The engine's ``held_from`` (frame index, 0-based) or ``None``."""
    try:
        return None if v is None else int(v)
    except (TypeError, ValueError):
        return None


def pair_distance(points: np.ndarray, a: str, b: str) -> float | None:
    """Distance between sensitive points ``a`` and ``b`` of one frame's points (55, 3), metres."""
    if points is None or a not in POINT_INDEX or b not in POINT_INDEX:
        return None
    return _num(np.linalg.norm(points[POINT_INDEX[a]] - points[POINT_INDEX[b]]))


def infer_held_from(rel: dict, i: int, source_points: np.ndarray, tol: float = 1e-6) -> int | None:
    """The frame a relation's key pair and d1 were taken from, when it is not frame ``i``.

    Uses the engine's ``held_from`` when it reports one.  Otherwise compares the
    reported d1 with the key pair's distance on the source character
    (``source_points`` (N, 55, 3), metres, forward kinematics of the clip): when
    they differ at frame ``i`` the pair was held (the temporal ramp borrows the
    pair of the nearest frame with the contact), and the nearest frame whose
    distance equals d1 is returned (``-1`` when none matches).
    """
    if rel.get("held_from") is not None:
        return rel["held_from"] if rel["held_from"] != i else None
    if not rel["key"] or rel["d1"] is None or source_points is None:
        return None
    a, b = rel["key"][0]
    if a not in POINT_INDEX or b not in POINT_INDEX:
        return None
    d = np.linalg.norm(source_points[:, POINT_INDEX[a]] - source_points[:, POINT_INDEX[b]], axis=-1)
    if i < len(d) and abs(d[i] - rel["d1"]) <= tol:
        return None
    match = np.flatnonzero(np.abs(d - rel["d1"]) <= tol)
    return int(match[np.argmin(np.abs(match - i))]) if match.size else -1


def frame_distances(rel: dict, points_by_role: dict) -> dict:
    """The relation's key and secondary distances in this frame on each pane's character.

    ``points_by_role``: role (``source``, ``direct``, ``retargeted``) -> points
    (55, 3) of the frame, metres.  Returns ``{"key": {role: m}, "secondary": {role: m}}``.
    """
    out = {"key": {}, "secondary": {}}
    for kind in out:
        if not rel[kind]:
            continue
        a, b = rel[kind][0]
        for role, pts in points_by_role.items():
            d = pair_distance(pts, a, b)
            if d is not None:
                out[kind][role] = d
    return out


def highlight_pairs(info: dict) -> list[tuple[str, str, str, None]]:
    """``(kind, a, b, None)`` for every key and secondary pair of the frame (for the viewport;
    pairs with a user point, which the viewport does not draw, are left out)."""
    out = []
    for r in relations(info):
        out += [("key", a, b, None) for a, b in r["key"]]
        out += [("secondary", a, b, None) for a, b in r["secondary"]]
    return [p for p in out if p[1] in POINT_INDEX and p[2] in POINT_INDEX]


def side_rows(info: dict) -> list[dict]:
    """Per side: G, its three terms, key-point error (m) and the flags."""
    rows = []
    for s, label in SIDES.items():
        d = info.get(s)
        if not isinstance(d, dict):
            continue
        terms = d.get("G_terms")
        terms = list(terms) if isinstance(terms, (list, tuple)) and len(terms) == 3 else [None] * 3
        rows.append({"side": label, "G": _num(d.get("G")), "terms": [_num(t) for t in terms],
                     "key_error": _num(d.get("key_error")),
                     "unreachable": bool(d.get("unreachable", False)),
                     "clamped": bool(d.get("clamped", False))})
    return rows


def clip_summary(diagnostics: dict, n_frames: int) -> dict:
    """Whole-clip summary: frames with relations, worst key error, flagged frames, mean G."""
    rel = diagnostics.get("relations") or []
    out = {"frames": int(n_frames),
           "frames_with_relations": int(sum(1 for r in rel if r))}
    for s, label in SIDES.items():
        d = diagnostics.get(s)
        if not isinstance(d, dict):
            continue
        err = np.asarray(d.get("key_error", []), float)
        G = np.asarray(d.get("G", []), float)
        out[label] = {
            "max_key_error": float(np.nanmax(err)) if err.size and np.isfinite(err).any() else None,
            "mean_G": float(np.nanmean(G)) if G.size and np.isfinite(G).any() else None,
            "unreachable_frames": int(np.count_nonzero(np.asarray(d.get("unreachable", []), bool))),
            "clamped_frames": int(np.count_nonzero(np.asarray(d.get("clamped", []), bool))),
        }
    return out
