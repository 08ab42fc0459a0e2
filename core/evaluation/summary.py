"""The statistics of one side of an evaluation (a target's clips, before or after
retargeting): what :mod:`.evaluate`, :mod:`.sides` (its workers) and
``core.benchmark.score`` compute from the per-clip metrics.

Its own module so that the sides and the evaluation both import it and not each other.
"""

from __future__ import annotations

import numpy as np

from ..model.clip import CONTACT_CLASSES
from .contacts import KINDS, prf

#: penetration deeper than this counts (mm)
PENETRATION_MM = 5.0
#: histogram bin edges of key-vector errors, mm (the last bin is open)
ERROR_BINS = (0.0, 0.1, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0)


def side_stats(metrics, recs, clips) -> dict:
    """Recognition, key-vector error, limits, penetration beyond the source, hand shape, jitter
    and confusions of one side (a target's clips ``clips`` recognized as ``recs``, with their
    ``metrics``): the ``stats`` of a side of ``evaluate`` and of ``benchmark score``."""
    e = np.concatenate([m.errors for m in metrics]) if metrics else np.zeros(0)
    ok = [r.word == c.gloss for r, c in zip(recs, clips)]
    per_class = {}
    for cc in CONTACT_CLASSES:
        sel = [o for o, c in zip(ok, clips) if c.contact_class == cc]
        if sel:
            per_class[cc] = {"words": len(sel), "recognized": int(sum(sel)), "rate": sum(sel) / len(sel)}
    counts, _ = np.histogram(np.minimum(e, ERROR_BINS[-1]), bins=list(ERROR_BINS) + [np.inf])
    same = np.concatenate([m.same_pair[m.active] for m in metrics]) if metrics else np.zeros(0, bool)
    return {
        "recognized": int(sum(ok)), "words": len(ok), "recognition_rate": sum(ok) / max(len(ok), 1),
        "rejected": int(sum(r.word is None for r in recs)),
        "by_contact_class": per_class,
        "contact_frames": int(sum(int(m.active.any(axis=1).sum()) for m in metrics)),
        "key_error_median_mm": float(np.median(e)) if e.size else None,
        "key_error_p95_mm": float(np.percentile(e, 95)) if e.size else None,
        "key_error_max_mm": float(e.max()) if e.size else None,
        "same_pair_share": float(same.mean()) if same.size else None,
        "limit_violations": int(sum(m.limit_violations for m in metrics)),
        "clips_with_limit_violations": int(sum(m.limit_violations > 0 for m in metrics)),
        "head_penetration_excess_max_mm": float(max(
            (np.maximum(m.head_penetration_mm - m.source_head_penetration_mm, 0).max() for m in metrics),
            default=0.0)),
        "hand_penetration_excess_max_mm": float(max(
            (np.maximum(m.hand_penetration_mm - m.source_hand_penetration_mm, 0).max() for m in metrics),
            default=0.0)),
        "hand_shape_max_deg": float(max((m.hand_shape_deg.max() for m in metrics), default=0.0)),
        "jitter_max_rad_s2": float(max((m.jitter for m in metrics), default=0.0)),
        "error_histogram": {"edges_mm": list(ERROR_BINS), "counts": counts.tolist()},
        "confusions": confusions(recs, clips),
    }


def _q(a, q):
    return float(np.percentile(a, q)) if a.size else None


def _cat(metrics, key):
    parts = [m.contacts[key] for m in metrics]
    return np.concatenate(parts) if parts else np.zeros(0)


def _penetration(metrics) -> dict:
    out = {}
    frames = max(sum(m.active.shape[0] for m in metrics), 1)
    for vol in ("head", "torso"):
        t = np.concatenate([m.probe_penetration_mm[vol] for m in metrics])
        src = np.concatenate([m.source_probe_penetration_mm[vol] for m in metrics])
        out[vol] = {"frames_over": int((t > PENETRATION_MM).sum()),
                    "share_over": float((t > PENETRATION_MM).sum() / frames),
                    "max_mm": float(t.max()) if t.size else 0.0,
                    "frames_over_source": int((t - src > PENETRATION_MM).sum()),
                    "source_frames_over": int((src > PENETRATION_MM).sum()),
                    "source_max_mm": float(src.max()) if src.size else 0.0}
    return out


def contact_stats(metrics, reference=None) -> dict:
    """Every-contact statistics of a target's clips (``reference``: the direct copies' metrics, same order)."""
    counts = {k: np.sum([m.contacts["counts"][k] for m in metrics], axis=0).astype(int).tolist()
              if metrics else [0, 0, 0] for k in KINDS}
    total = np.sum([counts[k] for k in KINDS], axis=0).astype(int).tolist()
    err, hl = _cat(metrics, "distance_error_m") * 1000.0, _cat(metrics, "distance_error_hl")
    palm, fing, shape = (_cat(metrics, k) for k in ("palm_normal_deg", "finger_direction_deg",
                                                      "hand_shape_free_deg"))
    acc = [m.contacts["peak_acceleration"] for m in metrics]
    src = [m.contacts["source_peak_acceleration"] for m in metrics]
    drift = [m.contacts["body_drift_m"] for m in metrics if m.contacts["body_drift_m"] is not None]
    out = {"contact": {"all": prf(*total), **{k: prf(*counts[k]) for k in KINDS}},
           "contact_distance_error": {"median_mm": _q(err, 50), "p95_mm": _q(err, 95),
                                      "max_mm": float(err.max()) if err.size else None,
                                      "median_hl": _q(hl, 50), "p95_hl": _q(hl, 95),
                                      "max_hl": float(hl.max()) if hl.size else None},
           "penetration": _penetration(metrics) if metrics else {},
           "palm_normal_error_deg": {"p95": _q(palm, 95), "max": float(palm.max()) if palm.size else None},
           "finger_direction_error_deg": {"p95": _q(fing, 95), "max": float(fing.max()) if fing.size else None},
           "hand_shape_error_free_deg": {"p95": _q(shape, 95), "max": float(shape.max()) if shape.size else None},
           "peak_acceleration_m_s2": {"max": max(acc, default=0.0), "source_max": max(src, default=0.0),
                                      "ratio_to_source_max": max((a / max(b, 1e-9) for a, b in zip(acc, src)),
                                                                 default=None)},
           "body_drift_max_mm": 1000.0 * max(drift) if drift else None}
    if reference is not None:
        ref = [m.contacts["peak_acceleration"] for m in reference]
        out["peak_acceleration_m_s2"]["ratio_to_direct_max"] = max(
            (a / max(b, 1e-9) for a, b in zip(acc, ref)), default=None)
    return out


def contact_error_max_mm(m):
    """The largest contact distance error of one clip's metrics, mm (None without contacts)."""
    e = m.contacts["distance_error_m"]
    return float(e.max()) * 1000.0 if e.size else None


def confusions(recs, clips) -> dict:
    """Per contact class: the words not recognized as themselves, ``{class: {gloss: read as or None}}``."""
    out = {}
    for r, c in zip(recs, clips):
        if r.word != c.gloss:
            out.setdefault(c.contact_class, {})[c.gloss] = r.word
    return out


def retarget_all(clips, source, target):
    """The retargeted clips, vectorised in blocks (``retarget_batch_iter``: only the clips
    are kept, not the diagnostics); an engine failure becomes a one-line
    SignRetargetError naming the target."""
    from ..errors import SignRetargetError
    from ..retarget import retarget_batch_iter
    try:
        return [r.clip for r in retarget_batch_iter(clips, source, target)]
    except ImportError:
        raise
    except SignRetargetError:
        raise
    except Exception as e:  # noqa: BLE001 -- any engine bug must not end in a traceback
        raise SignRetargetError(f"retargeting the library to {target.name} failed: "
                                f"{type(e).__name__}: {e}") from e
