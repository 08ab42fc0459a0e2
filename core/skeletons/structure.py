"""Mapping a skeleton from its tree alone, when no name table applies.

Bone lengths and branching only (never the zero pose's bone directions, which
some files -- LaFAN1, Bandai-Namco -- lay all along one axis), in this order:

* hips: the root (or its only child when the root is a ground bone that
  carries a branching joint);
* spine and chest: the spine is the hips' child subtree holding the most joints
  (the arms and the head hang from it, so feet with five toe chains never count);
  walking up it, the chest is the first joint with three non-leaf children, or
  two that mirror each other (bone-length sequences within 15 %);
* arms: of the chest's non-leaf children, the most mirror-like pair (a pair
  named left/right first); down each, through single children to the hand: a
  joint with three or more non-leaf children (fingers), or whose branches all
  reach less than :data:`WRIST_REACH` of the bone before it (stub fingers), or a
  leaf; wrist, elbow and shoulder are the last three distinct joints, a fourth
  one is the clavicle (so hands without fingers are accepted); a chain whose last
  joint is a leaf with an End Site as long as a forearm has no hand joint: that
  joint is the elbow, the one before it the shoulder (the import adds the wrist at
  the End Site, :mod:`.nohand`);
* head: the chest's other child that reaches farthest; along it the head is
  where the chain fans out (a face) or its last joint, unless that is a stub
  (no End Site, or one shorter than a quarter of the bone before it: then it is
  the head top and its parent the head); the first joint of the chain is the neck;
* chest (``vl1``): of the spine joints up to that chest, the one nearest 64 % of
  the way from the hips to the shoulders (where our chest joint sits on the
  standard character), see :func:`chest_pivot`;
* fingers: of the five chains, the thumb is the one whose proximal joint lies
  nearest the wrist; the other four are ordered by the distance of their
  knuckle from the thumb's (index nearest).  The last three joints of each
  chain are the three phalanges (a fourth, first one is a metacarpal);
* sides: from the names when the two arms carry a side (``Shoulder_L``), else
  from the facing (the feet's toes, else the thumbs, else the file's usual
  forward): the hand on the character's left is ``l``.
"""

from __future__ import annotations

import numpy as np

from .conventions import Mapping
from .names import side_of
from .nohand import FOREARM_TIP, is_forearm_end  # noqa: F401 (FOREARM_TIP: re-exported)

DIGITS = ("thumb", "index", "middle", "ring", "pinky")
CHEST_FRACTION = 0.64
#: a head chain's last joint whose End Site is shorter than this fraction of the bone
#: before it is the head top (Mixamo's HeadTop_End), not the head
HEAD_TOP_STUB = 0.25


class Tree:
    """Children, depth-first chains and rest positions of a BVH's joints."""

    def __init__(self, bvh):
        self.bvh = bvh
        self.pos = bvh.rest_positions()
        self.kids = [[] for _ in bvh.joints]   # one pass, not a search per joint
        for i, j in enumerate(bvh.joints):
            if 0 <= j.parent < len(self.kids):
                self.kids[j.parent].append(i)

    def parent(self, i):
        return self.bvh.joints[i].parent

    def chain(self, i) -> list:
        """``i`` and its first-child descendants down to a leaf."""
        out = [i]
        while self.kids[out[-1]]:
            out.append(self.kids[out[-1]][0])
        return out

    def tip(self, i) -> np.ndarray:
        e = self.bvh.joints[i].end_site
        return self.pos[i] + (e if e is not None else 0.0)

    def ancestors(self, i) -> list:
        out = []
        while i >= 0:
            out.append(i)
            i = self.parent(i)
        return out

    def subtree(self, i) -> list:
        out, todo = [], [i]
        while todo:
            j = todo.pop()
            out.append(j)
            todo += self.kids[j]
        return out


def fingers_below(tree: Tree, wrist: int, side: str) -> dict:
    """Role -> joint index of the five fingers under ``wrist`` ({} unless there are
    five child chains of at least three joints)."""
    chains = [tree.chain(k) for k in tree.kids[wrist]]
    chains = [c for c in chains if len(c) >= 3]
    if len(chains) != 5:
        return {}
    base = [c[-3] for c in chains]
    d = [np.linalg.norm(tree.pos[b] - tree.pos[wrist]) for b in base]
    t = int(np.argmin(d))
    rest = sorted((k for k in range(5) if k != t),
                  key=lambda k: np.linalg.norm(tree.pos[base[k]] - tree.pos[base[t]]))
    out = {}
    for digit, k in zip(DIGITS, [t] + rest):
        for n, j in enumerate(chains[k][-3:], start=1):
            out[f"{side}_{digit}{n}"] = j
    return out


def _distinct(tree: Tree, path: list) -> list:
    """Drop joints that sit where the next one sits (zero-length bones)."""
    out = []
    for j in path:
        if out and np.linalg.norm(tree.bvh.joints[j].offset) < 1e-6:
            out[-1] = j
        else:
            out.append(j)
    return out


def _reach(tree: Tree, i: int, memo: dict) -> float:
    """Length of the longest bone path from joint ``i`` down (End Sites included),
    from bone lengths only (so a zero pose with every bone along one axis still works)."""
    if i in memo:
        return memo[i]
    e = tree.bvh.joints[i].end_site
    best = float(np.linalg.norm(e)) if e is not None else 0.0
    for k in tree.kids[i]:
        best = max(best, float(np.linalg.norm(tree.bvh.joints[k].offset)) + _reach(tree, k, memo))
    memo[i] = best
    return best


def _size(tree: Tree, i: int) -> int:
    return len(tree.subtree(i))


def _chain_lengths(tree: Tree, i: int, memo: dict) -> list:
    """Bone lengths along the longest path from ``i`` (zero-length bones dropped)."""
    out = []
    while True:
        kids = tree.kids[i]
        if not kids:
            e = tree.bvh.joints[i].end_site
            if e is not None and np.linalg.norm(e) > 1e-9:
                out.append(float(np.linalg.norm(e)))
            return out
        k = max(kids, key=lambda c: np.linalg.norm(tree.bvh.joints[c].offset) + _reach(tree, c, memo))
        n = float(np.linalg.norm(tree.bvh.joints[k].offset))
        if n > 1e-9:
            out.append(n)
        i = k


def _likeness(a: list, b: list) -> float:
    """How alike two limbs' bone-length sequences are (0 = the same)."""
    if not a or not b:
        return float("inf")
    n = max(len(a), len(b))
    a = a + [0.0] * (n - len(a))
    b = b + [0.0] * (n - len(b))
    return sum(abs(x - y) for x, y in zip(a, b)) / (sum(a) + sum(b))


def _spine_and_chest(tree: Tree, hips: int):
    """(joints from the hips' child up to the chest, the chest) -- the chest is the first
    joint up the spine where two mirrored limbs (the arms) branch off; the spine is the
    hips' child subtree holding the most joints (arms and head hang from it)."""
    kids = tree.kids[hips]
    if not kids:
        return [], None
    j = max(kids, key=lambda k: _size(tree, k))
    path = []
    while True:
        path.append(j)
        big = [k for k in tree.kids[j] if tree.kids[k]]      # children that are not leaves
        if len(big) >= 3 or (len(big) == 2 and len(tree.kids[j]) >= 2 and _pairs(tree, big)):
            return path, j
        if not big:
            return path, None
        j = max(big, key=lambda k: _size(tree, k))


def _pairs(tree: Tree, kids: list) -> bool:
    memo = {}
    a, b = (_chain_lengths(tree, k, memo) for k in kids[:2])
    return _likeness(a, b) < 0.15


def _arm_roots(tree: Tree, chest: int):
    """(the two mirrored children of the chest that are the arms, its other children)."""
    big = [k for k in tree.kids[chest] if tree.kids[k]]
    memo = {}
    L = {k: _chain_lengths(tree, k, memo) for k in big}
    best = None
    for x in range(len(big)):
        for y in range(x + 1, len(big)):
            a, b = big[x], big[y]
            sim = _likeness(L[a], L[b])
            side_a, side_b = side_of(tree.bvh.names[a]), side_of(tree.bvh.names[b])
            if side_a and side_b and side_a != side_b:
                sim -= 1.0          # named as a left/right pair
            if best is None or sim < best[0]:
                best = (sim, a, b)
    if best is None:
        return None, big
    return (best[1], best[2]), [k for k in tree.kids[chest] if k not in best[1:]]


#: a branching joint of the arm chain is the wrist unless its largest branch reaches at
#: least this fraction of the last bone before it (then the branch goes on: twist bones)
WRIST_REACH = 0.6


def _arm_chain(tree: Tree, root: int) -> list:
    """Joints from the arm's first joint down to the hand: through single children; at a
    joint with three or more non-leaf children (fingers), or whose branches all reach less
    than :data:`WRIST_REACH` of the bone before it (a hand with stub fingers), it stops."""
    memo = {}
    path, j, last = [root], root, 0.0
    while True:
        kids = tree.kids[j]
        if not kids:
            return path
        if len(kids) > 1:
            if sum(1 for k in kids if tree.kids[k]) >= 3:
                return path
            k = max(kids, key=lambda c: np.linalg.norm(tree.bvh.joints[c].offset) + _reach(tree, c, memo))
            r = float(np.linalg.norm(tree.bvh.joints[k].offset)) + _reach(tree, k, memo)
            if r < WRIST_REACH * last:
                return path
        else:
            k = kids[0]
        n = float(np.linalg.norm(tree.bvh.joints[k].offset))
        if n > 1e-9:
            last = n
        path.append(k)
        j = k


def _head_chain(tree: Tree, root: int):
    """(head, neck, head top) along the chain from ``root``: the head is where the chain
    fans out (a face: two or more children; its longest leaf child is the head top) or
    its last joint (a leaf without End Site, with a short one after a longer bone, or
    named ``...Top``/``...End``/``...Tip`` is the head top)."""
    ch, j = [root], root
    while len(tree.kids[j]) == 1:
        j = tree.kids[j][0]
        ch.append(j)
    last, head_top = ch[-1], None
    last_name = tree.bvh.names[last].lower()
    if not tree.kids[last] and len(ch) > 1:
        stub = np.linalg.norm(tree.tip(last) - tree.pos[last])
        bone = np.linalg.norm(tree.bvh.joints[last].offset)
        named = any(w in last_name for w in ("top", "end", "tip", "nub", "site"))
        if (tree.bvh.joints[last].end_site is None or named
                or 1e-9 < stub < HEAD_TOP_STUB * bone):    # an End Site 0 0 0 (LaFAN1) marks nothing
            head_top, last = last, ch[-2]
    leaves = [k for k in tree.kids[last] if not tree.kids[k]]
    if len(tree.kids[last]) >= 2 and leaves:     # a face: its longest leaf bone is the head top
        head_top = max(leaves, key=lambda k: np.linalg.norm(tree.bvh.joints[k].offset))
    neck = ch[0] if ch[0] != last else None
    return last, neck, head_top


def _hips(tree: Tree) -> int:
    """The root, or its only child when the root is a ground bone above a branching joint."""
    if len(tree.kids[0]) == 1 and len(tree.kids[tree.kids[0][0]]) >= 3:
        return tree.kids[0][0]
    return 0


def _ancestors_of(bvh, i) -> list:
    out = []
    while i >= 0:
        out.append(i)
        i = bvh.joints[i].parent
    return out


def upper_chest(bvh, joints: dict):
    """The joint both mapped upper arms hang from (their lowest common ancestor) when it
    lies strictly between the mapped hips and head; None otherwise."""
    where = {n: i for i, n in enumerate(bvh.names)}
    try:
        ls, rs = where[joints["l_shoulder"]], where[joints["r_shoulder"]]
        hips, head = where[joints["HumanoidRoot"]], where[joints["skullbase"]]
    except KeyError:
        return None
    a = set(_ancestors_of(bvh, rs))
    lca = next((x for x in _ancestors_of(bvh, ls) if x in a), None)
    if lca is None or lca == hips or lca not in _ancestors_of(bvh, head) \
            or hips not in _ancestors_of(bvh, lca):
        return None
    return lca


def chest_pivot(bvh, joints: dict):
    """The layout's own chest joint for our chest pivot ``vl1``: of the spine joints above
    the hips up to the upper chest (the joint both arms hang from), the one nearest
    :data:`CHEST_FRACTION` of the way from the hips to the shoulders (where our chest
    joint sits), in the rest pose.  None when there is no upper chest, or the rest pose
    does not rise from the hips to the shoulders (a zero pose that is not a rest pose)."""
    lca = upper_chest(bvh, joints)
    if lca is None:
        return None
    where = {n: i for i, n in enumerate(bvh.names)}
    hips = where[joints["HumanoidRoot"]]
    P = bvh.rest_positions()
    sh = (P[where[joints["l_shoulder"]]] + P[where[joints["r_shoulder"]]]) / 2 - P[hips]
    L = float(np.linalg.norm(sh))
    if L < 1e-9:
        return None
    u = sh / L
    path = [j for j in reversed(_ancestors_of(bvh, lca)) if hips in _ancestors_of(bvh, j) and j != hips]
    frac = [float((P[j] - P[hips]) @ u) / L for j in path]
    if frac[-1] < 0.3 or any(y < x - 0.05 for x, y in zip(frac, frac[1:])):
        return None
    k = min(range(len(path)), key=lambda i: (abs(frac[i] - CHEST_FRACTION), -i))
    return bvh.names[path[k]]


def by_structure(bvh) -> Mapping:
    """A :class:`Mapping` from the tree alone (kind ``structure``); ``notes`` say what is
    missing.  Bone lengths and branching only, not the zero pose's directions, find the
    limbs: the spine is the hips' largest branch, the chest the first joint up it where
    two mirrored limbs branch off (the arms; toes and fingers never count: they hang off
    the legs and the arms), the chest's other branch is the neck and head."""
    tree = Tree(bvh)
    notes = []
    hips = _hips(tree)
    joints = {"HumanoidRoot": hips}
    spine, chest = _spine_and_chest(tree, hips)
    pair, others = _arm_roots(tree, chest) if chest is not None else (None, [])
    if pair is None:
        notes.append("no joint up the spine where two arms branch off: arms cannot be "
                     "found from the tree")
        return _result(bvh, joints, notes)
    arms = []
    for r in pair:
        arms.append((None, _distinct(tree, _arm_chain(tree, r))))
    if others:
        memo = {}
        hroot = max(others, key=lambda k: _reach(tree, k, memo) + np.linalg.norm(tree.bvh.joints[k].offset))
        head, neck, head_top = _head_chain(tree, hroot)
    else:
        head = neck = head_top = None
    if head is None:
        notes.append("no head joint found")
    else:
        joints["skullbase"] = head
        if neck is not None:
            joints["vc7"] = neck
        if head_top is not None:
            joints["head_top"] = head_top
    joints["vl1"] = chest        # the upper chest; moved to the layout's chest pivot below
    arms = [(p[-1], p) for _, p in arms]
    sides = _sides(tree, arms, hips, head)
    for (h, path), s in zip(arms, sides):
        if len(path) >= 2 and is_forearm_end(tree.bvh, h, tree.kids):
            # no hand joint: shoulder and elbow here, the wrist is added at the forearm's
            # End Site on import (core.skeletons.nohand)
            notes.append(f"the {'left' if s == 'l' else 'right'} arm chain ends at "
                         f"{tree.bvh.names[h]}, whose End Site is as long as a forearm: "
                         "no hand joint")
            joints[f"{s}_elbow"], joints[f"{s}_shoulder"] = path[-1], path[-2]
            continue
        if len(path) < 3:
            notes.append(f"the {'left' if s == 'l' else 'right'} arm chain has fewer than three joints")
            continue
        joints[f"{s}_wrist"], joints[f"{s}_elbow"], joints[f"{s}_shoulder"] = path[-1], path[-2], path[-3]
        f = fingers_below(tree, h, s)
        if not f:
            notes.append(f"no chain with five branches of three joints below the "
                         f"{'left' if s == 'l' else 'right'} arm: fingers are left at rest")
        joints.update(f)
    names = {r: bvh.names[i] for r, i in joints.items()}
    pivot = chest_pivot(bvh, names)
    if pivot is not None:
        joints["vl1"] = bvh.names.index(pivot)
    return _result(bvh, joints, notes)


def _sides(tree: Tree, arms, hips, head) -> tuple:
    """('l', 'r') or ('r', 'l') for the two arms: from their names when they say a side
    (``Shoulder_L``), else from the facing direction."""
    named = [side_of(tree.bvh.names[p[0]]) or side_of(tree.bvh.names[h]) for h, p in arms]
    if set(named) == {"l", "r"}:
        return tuple(named)
    up = tree.pos[head] - tree.pos[hips] if head is not None else np.array([0.0, 1.0, 0.0])
    up = up / (np.linalg.norm(up) or 1.0)
    fwd = _facing(tree, arms, hips, up)
    left = np.cross(up, fwd)
    x0 = (tree.pos[arms[0][0]] - tree.pos[hips]) @ left
    return ("l", "r") if x0 > 0 else ("r", "l")


def _facing(tree: Tree, arms, hips, up) -> np.ndarray:
    arm_joints = {j for _, p in arms for j in p}
    feet = []
    for k in tree.kids[hips]:
        sub = tree.subtree(k)
        if arm_joints & set(sub):
            continue
        ch = tree.chain(k)
        if len(ch) >= 3 and (tree.pos[ch[-1]] - tree.pos[hips]) @ up < 0:
            v = tree.tip(ch[-1]) - tree.pos[ch[-2]]
            feet.append(v - (v @ up) * up)
    if feet and np.linalg.norm(np.mean(feet, axis=0)) > 1e-9:
        return np.mean(feet, axis=0) / np.linalg.norm(np.mean(feet, axis=0))
    thumbs = []
    for h, _ in arms:
        f = fingers_below(tree, h, "l")
        if f:
            v = tree.tip(f["l_thumb3"]) - tree.pos[h]
            thumbs.append(v - (v @ up) * up)
    if thumbs and np.linalg.norm(np.mean(thumbs, axis=0)) > 1e-9:
        return np.mean(thumbs, axis=0) / np.linalg.norm(np.mean(thumbs, axis=0))
    return np.array([0.0, 1.0, 0.0]) if abs(up[2]) > 0.7 else np.array([0.0, 0.0, 1.0])


def _result(bvh, joints: dict, notes: list) -> Mapping:
    names = bvh.names
    return Mapping("structure", "found from the tree (no name table applied)",
                   {r: names[i] for r, i in joints.items()},
                   how={r: "structure" for r in joints}, notes=notes)
