"""Which constraint each hand takes in each frame, and its key point's goal.

Each hand takes the relation it is closest in (its head relation or the hands
one); hand-head pairs are mapped with one end fixed, hand-hand pairs with both
ends moving -- or with one end fixed when the other hand is held by the head,
resolved once that hand is solved (``fixed_to_other``).
"""

from __future__ import annotations

import numpy as np

from .mapping import map_fixed, map_moving


def use_head(tracks):
    """Per side (N,) bool: the hand takes its head relation (else the hands one).

    A hand closer to the head than to the other hand takes the head relation; a
    head pin always does.  Where a hands pin is active and both hands would take
    the head, the hand not pinned to the head (the right one first) takes the
    hands pin instead, its other end held by the head; with one hand on the head
    the other takes the pin with that end fixed, so both contacts are kept.
    """
    hands = tracks["hands"]
    use = {}
    for s in "rl":
        t = tracks[f"{s}-head"]
        auto = (t.weight > 0) & ((t.d1 <= hands.d1) | (hands.weight <= 0) | (t.weight > hands.weight))
        use[s] = auto | t.pinned
    both = use["r"] & use["l"] & hands.pinned
    pin_r, pin_l = tracks["r-head"].pinned, tracks["l-head"].pinned
    use["r"] &= ~(both & ~pin_r)
    use["l"] &= ~(both & pin_r & ~pin_l)
    return use


def hand_goals(tracks, P_src, P_dir):
    """Per side: key point index (N,), goal (N, 3), weight (N,), relation name (N,) and
    the pending one-end-fixed hand-hand constraints, resolved after the head ones."""
    N = P_src.shape[0]
    i = np.arange(N)
    hands, rh, lh = tracks["hands"], tracks["r-head"], tracks["l-head"]
    goals = {}
    on_head = use_head(tracks)
    use_hands = {s: (~on_head[s]) & (hands.weight > 0) for s in "rl"}
    for s, tr in (("r", rh), ("l", lh)):
        k = np.where(on_head[s], tr.key_a, -1)
        # hand-hand: right is key_a, left is key_b
        kh = hands.key_a if s == "r" else hands.key_b
        k = np.where(use_hands[s], kh, k)
        goal = np.full((N, 3), np.nan)
        w = np.zeros(N)
        rel = np.full(N, "", dtype=object)
        m = on_head[s]
        if m.any():
            t1, _ = map_fixed(P_src[i, tr.key_a], P_src[i, tr.key_b], P_dir[i, tr.key_b])
            goal[m] = t1[m]
            w[m] = tr.weight[m]
            rel[m] = tr.name
        goals[s] = {"k": k, "goal": goal, "w": w, "rel": rel,
                    "fixed_to_other": np.zeros(N, bool)}
    both = use_hands["r"] & use_hands["l"]
    if both.any():
        tr_, tl_ = map_moving(P_src[i, hands.key_a], P_src[i, hands.key_b],
                              P_dir[i, hands.key_a], P_dir[i, hands.key_b])
        for s, t in (("r", tr_), ("l", tl_)):
            g = goals[s]
            g["goal"][both] = t[both]
            g["w"][both] = hands.weight[both]
            g["rel"][both] = "hands"
    for s, o in (("r", "l"), ("l", "r")):
        m = use_hands[s] & ~use_hands[o]
        if not m.any():
            continue
        g = goals[s]
        g["fixed_to_other"][m] = True
        g["w"][m] = hands.weight[m]
        g["rel"][m] = "hands"
    return goals


def blend_to_direct(goals, P_dir):
    """Blend the goals that depend only on the direct pose from where direct copying
    puts the key point to the mapped position by the weight (in place).  Returns per
    side the frames (indices) whose goal moved: the others keep the source angles."""
    moved = {}
    for s in "rl":
        g = goals[s]
        k = g["k"]
        N = k.shape[0]
        pd = np.where(k[:, None] >= 0, P_dir[np.arange(N), np.maximum(k, 0)], np.nan)
        ready = (g["w"] > 0) & ~g["fixed_to_other"]
        g["goal"] = np.where(ready[:, None], pd + g["w"][:, None] * (g["goal"] - pd), g["goal"])
        moved[s] = np.nonzero(ready & (np.linalg.norm(g["goal"] - pd, axis=1) > 1e-9))[0]
    return moved


def held_goals(goals, hands, P_src, P_now, side):
    """Goals of the hand-hand constraints of ``side`` whose other hand is held by the
    head, mapped with that hand (as solved, points P_now) fixed (in place).  Returns
    the frames whose goal moved."""
    g = goals[side]
    m = g["fixed_to_other"]
    i = np.arange(m.shape[0])
    mine, other = (hands.key_a, hands.key_b) if side == "r" else (hands.key_b, hands.key_a)
    t1, _ = map_fixed(P_src[i, mine], P_src[i, other], P_now[i, other])
    pd = P_now[i, mine]
    goal = pd + g["w"][:, None] * (t1 - pd)
    g["goal"] = np.where(m[:, None], goal, g["goal"])
    return np.nonzero(m & (np.linalg.norm(goal - pd, axis=1) > 1e-9))[0]
