"""The IK peer of ``signretarget bench``: ours against ikpy on the same arm goals.

A goal is one arm of one retargeted frame: the key point (a sensitive point on
the hand, at ``f`` in the wrist frame) at ``p`` and the hand at the source's
world orientation ``R`` (position + hand orientation).  Both solvers get the
same seven arm DOF, the character's joint limits and, for ikpy, the direct-copy
angles as the start:

* **ours**: :func:`core.retarget.armik.solve` (position exact, hand orientation
  and arm planes through the paper's G), one goal per call and, separately,
  all the goals of one arm of one target in one batched call (stated as such);
* **ikpy** (:mod:`ikpy`, ``Chain.inverse_kinematics`` with
  ``orientation_mode="all"``, its default least-squares optimizer): a chain of
  the same joints built from the target's bone offsets and DOF axes, in the
  frame of the shoulder's parent with its origin at the shoulder.

Reported: solves/s (time of the solve calls only, chains built beforehand),
the share reaching the position within 0.1 mm inside the limits, the median
and 95th percentile of the hand orientation error (degrees, against ``R``),
and the mean G of each.
"""

from __future__ import annotations

import time

import numpy as np

from core.model.kinematics import forward, limit_violations
from core.model.skeleton import DOFS, JOINT_INDEX
from core.retarget.armik import ArmChain, reference_normals, solve

TOL = 1e-4  # 0.1 mm
_JOINT_OF = ("shoulder",) * 3 + ("elbow",) * 2 + ("wrist",) * 2


def ikpy_chain(character, side, f):
    """An ikpy Chain of ``character``'s ``side`` arm ending at ``f`` (wrist frame, metres).

    Links in the order of :data:`core.retarget.armik.ARM_DOF_NAMES`: each joint's
    first DOF carries the bone offset from its parent, then rotates about its axis.
    """
    from ikpy.chain import Chain
    from ikpy.link import OriginLink, URDFLink
    ch = ArmChain.build(character, side)
    links, prev = [OriginLink()], None
    for d, joint in zip(ch.dof_idx, _JOINT_OF):
        name = f"{side}_{joint}"
        off = character.offsets[JOINT_INDEX[name]] if joint != prev and joint != "shoulder" else np.zeros(3)
        links.append(URDFLink(name=DOFS[d].name, origin_translation=off, origin_orientation=np.zeros(3),
                              rotation=np.array(DOFS[d].axis, dtype=float),
                              bounds=tuple(character.limits[d]), use_symbolic_matrix=False))
        prev = joint
    links.append(URDFLink(name="key_point", origin_translation=np.asarray(f, dtype=float),
                          origin_orientation=np.zeros(3), joint_type="fixed", use_symbolic_matrix=False))
    mask = [False] + [True] * 7 + [False]
    return Chain(links, active_links_mask=mask, name=f"{character.name}-{side}")


def _problem(target, source, qs, side, k, goal):
    """The inputs of one goal: chains, poses, hand offset f, goal rotation, reference normals."""
    ch, chs = ArmChain.build(target, side), ArmChain.build(source, side)
    P, Ps = forward(target, qs[None]), forward(source, qs[None])
    Rw, W = P.rotations[0, ch.wrist], P.positions[0, ch.wrist]
    f = Rw.T @ (P.points[0, k] - W)
    return {"ch": ch, "S": P.positions[0, ch.shoulder], "Rpar": P.rotations[0, ch.parent], "f": f,
            "p": np.asarray(goal, dtype=float), "R": Ps.rotations[0, chs.wrist],
            "ref": tuple(r[0] for r in reference_normals(chs, Ps, Ps.points[:, k])), "qs": qs, "k": k}


def _stack(probs, key):
    return np.stack([pr[key] for pr in probs])


def _solve_ours(probs):
    """Our arm IK on goals of one arm of one target, in one batched call; (n, 7) angles."""
    ch = probs[0]["ch"]
    ref = tuple(np.stack([pr["ref"][j] for pr in probs]) for j in range(3))
    sol = solve(ch, _stack(probs, "S"), _stack(probs, "Rpar"), _stack(probs, "f"), _stack(probs, "p"),
                _stack(probs, "R"), ref)
    return sol.angles


def _solve_ikpy(chain, pr):
    """ikpy on one goal, from the direct-copy angles; (7,) angles."""
    Rl = pr["Rpar"].T
    start = np.zeros(len(chain.links))
    lo, hi = pr["ch"].lo, pr["ch"].hi
    start[1:8] = np.clip(pr["qs"][pr["ch"].dof_idx], lo + 1e-6, hi - 1e-6)
    q = chain.inverse_kinematics(target_position=Rl @ (pr["p"] - pr["S"]), target_orientation=Rl @ pr["R"],
                                 orientation_mode="all", initial_position=start)
    return np.asarray(q[1:8])


def _score(target, source, pr, angles):
    """(within 0.1 mm and the limits, orientation error in degrees, G) of a solution."""
    from tools.bench_engine import _G_of
    side = pr["ch"].side
    q = pr["qs"].copy()
    q[pr["ch"].dof_idx] = angles
    P = forward(target, q[None])
    err = np.linalg.norm(P.points[0, pr["k"]] - pr["p"])
    ok = bool(err <= TOL and not limit_violations(target, q).any())
    Rd = P.rotations[0, pr["ch"].wrist].T @ pr["R"]
    ang = np.degrees(np.arccos(np.clip((np.trace(Rd) - 1.0) / 2.0, -1.0, 1.0)))
    return ok, float(ang), float(_G_of(target, source, q, pr["qs"], side, pr["k"]))


def peer_row(sample, clips, source, get_character):
    """Ours against ikpy on ``sample`` goals ``(target name, clip index, frame, side, point, goal)``."""
    try:
        import ikpy  # noqa: F401
    except ImportError:
        return {"name": "ikpy", "goals": 0, "missing": "ikpy is not installed (pip install ikpy)"}
    probs = [(name, s, _problem(get_character(name), source, clips[ci].dof[i], s, k, goal))
             for name, ci, i, s, k, goal in sample]
    chains = [ikpy_chain(get_character(n), s, pr["f"]) for n, s, pr in probs]
    t_one, t_ikpy, ours, peer = 0.0, 0.0, [], []
    for (name, _, pr), chain in zip(probs, chains):
        t = time.perf_counter()
        a = _solve_ours([pr])[0]
        t_one += time.perf_counter() - t
        t = time.perf_counter()
        b = _solve_ikpy(chain, pr)
        t_ikpy += time.perf_counter() - t
        tgt = get_character(name)
        ours.append(_score(tgt, source, pr, a))
        peer.append(_score(tgt, source, pr, b))
    groups = {}
    for j, (name, s, pr) in enumerate(probs):
        groups.setdefault((name, s), []).append(j)
    t_batch, batched = 0.0, [None] * len(probs)
    for (name, s), js in groups.items():
        t = time.perf_counter()
        ang = _solve_ours([probs[j][2] for j in js])
        t_batch += time.perf_counter() - t
        for j, a in zip(js, ang):
            batched[j] = _score(get_character(name), source, probs[j][2], a)
    return _summary(len(probs), t_one, t_batch, t_ikpy, ours, batched, peer, len(groups))


def _stats(rows):
    ok, ang, G = (np.array(c) for c in zip(*rows)) if rows else (np.zeros(0),) * 3
    return {"within_0.1mm": float(ok.mean()) if ok.size else None,
            "orientation_err_deg_median": float(np.median(ang)) if ang.size else None,
            "orientation_err_deg_p95": float(np.percentile(ang, 95)) if ang.size else None,
            "mean_G": float(G.mean()) if G.size else None}


def _summary(n, t_one, t_batch, t_ikpy, ours, batched, peer, calls):
    import ikpy
    out = {"name": f"ikpy {ikpy.__version__} (Chain.inverse_kinematics, orientation_mode='all', "
                   "least squares, joint-limit bounds, from the direct copy)",
           "goals": n, "batched_calls": calls,
           "ours_solves_per_s": n / t_one, "ours_batched_solves_per_s": n / t_batch,
           "peer_solves_per_s": n / t_ikpy,
           "ratio": t_ikpy / t_one, "ratio_batched": t_ikpy / t_batch}
    for key, rows in (("ours", ours), ("ours_batched", batched), ("peer", peer)):
        out.update({f"{key}_{k}": v for k, v in _stats(rows).items()})
    return out


def format_peer(p) -> list:
    """The peer's lines of the bench table."""
    if p.get("missing"):
        return [f"peer: {p['missing']}"]
    return [
        f"peer {p['name']} on the same {p['goals']} arm goals (key point on the hand + source hand orientation):",
        f"  solves/s: ours {p['ours_solves_per_s']:.0f} one goal per call ({p['ratio']:.1f}x ikpy), "
        f"ours {p['ours_batched_solves_per_s']:.0f} batched in {p['batched_calls']} calls "
        f"({p['ratio_batched']:.1f}x ikpy), ikpy {p['peer_solves_per_s']:.1f}",
        f"  within 0.1 mm and limits: ours {100 * p['ours_within_0.1mm']:.1f}% "
        f"(batched {100 * p['ours_batched_within_0.1mm']:.1f}%), ikpy {100 * p['peer_within_0.1mm']:.1f}%",
        f"  hand orientation error median/p95 deg: ours {p['ours_orientation_err_deg_median']:.2f}/"
        f"{p['ours_orientation_err_deg_p95']:.2f}, ikpy {p['peer_orientation_err_deg_median']:.2f}/"
        f"{p['peer_orientation_err_deg_p95']:.2f}; mean G ours {p['ours_mean_G']:.4f}, "
        f"ikpy {p['peer_mean_G']:.4f}"]
