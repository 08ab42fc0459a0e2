"""Mapping a skeleton from its tree alone, when no name table applies.

The rules, in order (rest pose, file units):

* hips: the root (or its only child when the root is a ground bone that
  carries a branching joint);
* hands: the joints with five child chains; the two of them are the hands and
  the chains above them, up to their common ancestor (the chest branch), the
  arms: wrist, elbow and shoulder are the last three distinct joints of the
  chain, a fourth one is the clavicle;
* head: among the chest branch's other children, the chain that reaches
  farthest; its last joint is the head, unless it is a stub (no End Site, or
  one shorter than a quarter of the bone before it: then it is the head top
  and its parent the head); the first joint of the chain is the neck;
* chest (``vl1``): the joint of the hips-to-chest chain nearest 64 % of the way
  from the hips to the shoulders (where our chest joint sits on the standard
  character);
* fingers: of the five chains, the thumb is the one whose proximal joint lies
  nearest the wrist; the other four are ordered by the distance of their
  knuckle from the thumb's (index nearest).  The last three joints of each
  chain are the three phalanges (a fourth, first one is a metacarpal);
* sides: from the facing (the feet's toes, else the thumbs, else the file's
  usual forward) the hand on the character's left is ``l``.
"""

from __future__ import annotations

import numpy as np

from .conventions import Mapping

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


def _hands(tree: Tree) -> list:
    return [i for i in range(len(tree.kids))
            if sum(1 for k in tree.kids[i] if len(tree.chain(k)) >= 2
                   or tree.bvh.joints[k].end_site is not None) == 5]


def _distinct(tree: Tree, path: list) -> list:
    """Drop joints that sit where the next one sits (zero-length bones)."""
    out = []
    for j in path:
        if out and np.linalg.norm(tree.pos[j] - tree.pos[out[-1]]) < 1e-6:
            out[-1] = j
        else:
            out.append(j)
    return out


def _head(tree: Tree, chest: int, arm_roots: set):
    heads = [k for k in tree.kids[chest] if k not in arm_roots]
    if not heads:
        return None, None, None
    top = max(heads, key=lambda k: max(np.linalg.norm(tree.tip(j) - tree.pos[chest])
                                        for j in tree.subtree(k)))
    ch = tree.chain(top)
    last = ch[-1]
    head_top = None
    if len(ch) > 1:     # a leaf joint without End Site, or with a stub one, marks the head top
        stub = np.linalg.norm(tree.tip(last) - tree.pos[last])
        bone = np.linalg.norm(tree.pos[last] - tree.pos[ch[-2]])
        if tree.bvh.joints[last].end_site is None or stub < HEAD_TOP_STUB * bone:
            head_top, last = last, ch[-2]
    neck = ch[0] if ch[0] != last else None
    return last, neck, head_top


def by_structure(bvh) -> Mapping:
    """A :class:`Mapping` from the tree alone (kind ``structure``); ``notes`` say what is missing."""
    tree = Tree(bvh)
    notes = []
    hips = 0
    if len(tree.kids[0]) == 1 and len(tree.kids[tree.kids[0][0]]) >= 3:
        hips = tree.kids[0][0]
    hands = _hands(tree)
    joints = {"HumanoidRoot": hips}
    if len(hands) != 2:
        notes.append(f"found {len(hands)} joints with five finger chains, not two: "
                     "arms cannot be found from the tree")
        return _result(bvh, joints, notes)
    a0, a1 = (list(reversed(tree.ancestors(h))) for h in hands)
    common = [x for x, y in zip(a0, a1) if x == y]
    chest_branch = common[-1]
    arms = []
    for h, anc in zip(hands, (a0, a1)):
        path = _distinct(tree, anc[len(common):])
        arms.append((h, path))
    head, neck, head_top = _head(tree, chest_branch, {p[0] for _, p in arms})
    if head is None:
        notes.append("no head joint found")
    else:
        joints["skullbase"] = head
        if neck is not None:
            joints["vc7"] = neck
        if head_top is not None:
            joints["head_top"] = head_top
    spine = _distinct(tree, common[common.index(hips) + 1:]) if hips in common else []
    sh = np.mean([tree.pos[p[-3 if len(p) >= 3 else 0]] for _, p in arms], axis=0) - tree.pos[hips]
    if spine:
        u = sh / (np.linalg.norm(sh) or 1.0)
        want = CHEST_FRACTION * np.linalg.norm(sh)
        joints["vl1"] = min(spine, key=lambda j: abs((tree.pos[j] - tree.pos[hips]) @ u - want))
    sides = _sides(tree, arms, hips, head)
    for (h, path), s in zip(arms, sides):
        if len(path) < 3:
            notes.append(f"the {'left' if s == 'l' else 'right'} arm chain has fewer than three joints")
            continue
        joints[f"{s}_wrist"], joints[f"{s}_elbow"], joints[f"{s}_shoulder"] = path[-1], path[-2], path[-3]
        f = fingers_below(tree, h, s)
        if not f:
            notes.append(f"no chain with five branches of three joints below the "
                         f"{'left' if s == 'l' else 'right'} arm: fingers are left at rest")
        joints.update(f)
    return _result(bvh, joints, notes)


def _sides(tree: Tree, arms, hips, head) -> tuple:
    """('l', 'r') or ('r', 'l') for the two arms, from the facing direction."""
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
