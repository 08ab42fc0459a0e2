"""The words of the large library: the 50 bundled words plus systematically generated ones.

Generated, not hand-written: every head region touched by several hand
points and shapes (right hand, left hand, both hands at once), the hand on
the chest, shoulder and arm, fingertip, pad and palm contacts between the
hands, pinches within one hand (hand shapes solved so that the thumb meets
a finger: :func:`core.authoring.fksolve.close_fingers`), strokes along the
head, the arm and the chest, near misses 2-3.5 cm off, and controls.
Orientations come from the geometry (the palm or fingers face the surface
at the head point), not from hand-tuned directions.  Glosses are
descriptive (``TAP2-GLABELLA-INDEX-TIP``); the words are synthetic, not signs
of a real language (``docs/library.md``).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..model.characters import get_character
from ..model.kinematics import forward
from ..model.skeleton import N_DOF
from . import handshapes
from .keyframes import Arm, At, Contact, Key, Sign, head_normal
from .signs import (BACK, BACKHAND, DOWN, FWD, KNUCKLE, LEFT, PAD, PALM, REST, RIGHT, SIGNS, TIP, UP,
                    chest, hover_head, touch_head, two_hands, v)

_FRONT = ("glabella_pt", "r_eye_pt", "l_eye_pt", "pronasale_pt", "stomion_pt", "menton_pt")
RIGHT_HEAD = ("skull_vertex_pt",) + _FRONT + ("r_tragion_pt", "r_cheek_pt", "l_cheek_pt")
LEFT_HEAD = ("l_eye_pt", "l_tragion_pt", "l_cheek_pt", "glabella_pt", "menton_pt", "stomion_pt")
#: hand configurations: name, shape, point (without side), how the hand meets the surface
CONFIGS = (("INDEX-TIP", "index", TIP["index"], "tip"), ("MIDDLE-TIP", "flat", TIP["middle"], "tip"),
           ("THUMB-TIP", "open", TIP["thumb"], "thumb"), ("INDEX-PAD", "flat", PAD["index"], "pad"),
           ("PALM", "flat", PALM, "palm"))
FINGERS = ("index", "middle", "ring", "pinky")
_DIGIT = {"thumb": 1, "index": 2, "middle": 3, "ring": 4, "pinky": 5}


def _short(pt: str) -> str:
    return pt.replace("_pt", "").replace("_", "-").upper()


def _mirror(d):
    return (-d[0], d[1], d[2])


def _orient(joe, head_pt, how, side="r"):
    """(fingers, palm) world directions for a hand meeting head point ``head_pt`` in manner ``how``."""
    n = head_normal(joe, head_pt)              # designed on the right side; mirrored at the end for the left
    inward = tuple(-n)
    up = np.array(UP) if abs(n[1]) < 0.8 else np.array(v((1, LEFT), (1, FWD)))
    tangent = up - np.dot(up, n) * n
    t = tuple(tangent / np.linalg.norm(tangent))
    if how == "tip":
        f, p = v((1, inward), (0.3, t), (0.2, LEFT)), DOWN if abs(n[1]) < 0.8 else BACK
    elif how == "thumb":
        f, p = v((1, t), (0.3, LEFT)), v((1, LEFT), (0.3, inward))
    else:                                       # pad or palm faces the surface
        f, p = t, inward
    return (f, p) if side == "r" else (_mirror(f), _mirror(p))


def _head_touches(joe):
    S = []
    for k, pt in enumerate(RIGHT_HEAD):
        for c, (name, shape, point, how) in enumerate(CONFIGS):
            taps = 1 + (k + c) % 2
            f, p = _orient(joe, pt, how)
            S.append(touch_head(f"{'TAP' if taps == 2 else 'TOUCH'}-{_short(pt)}-{name}", "synthetic",
                                shape, point, pt, f, p, taps=taps,
                                how=f"right hand ({shape}) {name.lower()} on the {_short(pt).lower()}"))
    for k, pt in enumerate(LEFT_HEAD):
        for name, shape, point, how in (CONFIGS[0], CONFIGS[4]):
            f, p = _orient(joe, _mirror_point(pt), how, side="l")
            S.append(touch_head(f"LEFT-{_short(pt)}-{name}", "synthetic", shape, point, pt, f, p, side="l",
                                taps=1 + k % 2, how=f"left hand ({shape}) {name.lower()} on the {_short(pt).lower()}"))
    return S


def _mirror_point(pt: str) -> str:
    return pt.replace("l_", "r_") if pt.startswith("l_") else pt.replace("r_", "l_") if pt.startswith("r_") else pt


def _both_head(joe):
    S = []
    for pr, (name, shape, point, how) in ((("r_cheek_pt", "l_cheek_pt"), CONFIGS[4]),
                                          (("r_cheek_pt", "l_cheek_pt"), CONFIGS[0]),
                                          (("r_tragion_pt", "l_tragion_pt"), CONFIGS[0]),
                                          (("r_tragion_pt", "l_tragion_pt"), CONFIGS[4]),
                                          (("r_eye_pt", "l_eye_pt"), CONFIGS[0]),
                                          (("skull_vertex_pt", "skull_vertex_pt"), CONFIGS[1])):
        fr, p_r = _orient(joe, pr[0], how)
        fl, p_l = _orient(joe, _mirror_point(pr[1]), how, side="l")
        off = (0.0, 0.0, 0.0) if pr[0] != pr[1] else (-0.03, 0.0, 0.0)

        def arms(out):
            return (Arm(shape, point, At("head", pr[0], out=out, offset=off), fr, p_r),
                    Arm(shape, point, At("head", pr[1], out=out, offset=_mirror(off)), fl, p_l))

        keys = [Key(0.0), Key(0.35, *arms(0.06)), Key(0.55, *arms(0.0)), Key(0.85, *arms(0.0)),
                Key(1.05, *arms(0.06)), Key(1.4)]
        glos = f"BOTH-{_short(pr[0]).replace('R-', '')}-{name}"
        b = (pr[0], pr[1]) if pr[0] != pr[1] else ("head surface", "head surface")
        contacts = [Contact(0.55, 0.85, f"r_{point}", b[0]), Contact(0.55, 0.85, f"l_{point}", b[1])]
        S.append(Sign(glos, "synthetic", "hand-head", keys, contacts,
                      f"both hands ({shape}) {name.lower()} on the {_short(pr[0]).lower()} and its mirror"))
    return S


def _torso_front(joe, dx, dy, out=0.0):
    from ..model.volumes import torso_box
    centre, half = torso_box(joe)
    return At("body", "vl1", offset=(centre[0] + dx, centre[1] + dy, centre[2] + half[2] + out))


def _hold(gloss, cls, side, arm_at, approach, contact, how, other=REST):
    """Approach, hold 0.3 s, release: one arm posed by ``arm_at(offset)``, the other held by ``other``."""
    z = (0.0, 0.0, 0.0)

    def key(t, a):
        return Key(t, r=a, l=other) if side == "r" else Key(t, r=other, l=a)

    keys = [Key(0.0), key(0.35, arm_at(approach)), key(0.55, arm_at(z)), key(0.85, arm_at(z)),
            key(1.05, arm_at(approach)), Key(1.4)]
    return Sign(gloss, "synthetic", cls, keys, [Contact(0.55, 0.85, *contact)] if contact else [], how)


def _body(joe):
    S = []
    ua = float(joe.body["upper_arm_radius"])
    fa = float(joe.body["forearm_radius"])
    for dy, where in ((0.08, "UPPER"), (-0.04, "MIDDLE")):
        for dx, lr in ((-0.06, "R"), (0.06, "L")):
            for name, shape, point, f, p in (("PALM", "flat", PALM, v((1, UP), (0.6, LEFT)), BACK),
                                             ("INDEX-TIP", "index", TIP["index"], v((1, BACK), (0.5, LEFT)), DOWN)):
                def at(off, dx=dx, dy=dy, shape=shape, point=point, f=f, p=p):
                    a = _torso_front(joe, dx, dy)
                    return Arm(shape, point, At(a.kind, a.name, offset=a.offset, world=off), f, p)
                S.append(_hold(f"CHEST-{where}-{lr}-{name}", "hand-body", "r", at, (0.0, 0.0, 0.06),
                               (f"r_{point}", "chest"), f"right {name.lower()} on the {where.lower()} chest"))
    for side, other in (("r", "l"), ("l", "r")):
        for name, shape, point, f, p in (("PALM", "flat", PALM, v((1, BACK), (0.3, UP)), DOWN),
                                         ("FINGERTIPS", "flat", TIP["middle"], v((1, BACK), (0.5, DOWN)), DOWN)):
            if side == "l":
                f, p = _mirror(f), _mirror(p)

            def at(off, side=side, other=other, shape=shape, point=point, f=f, p=p):
                return Arm(shape, point, At("body", f"{other}_shoulder", offset=(0.0, ua + 0.01, 0.0), world=off), f, p)
            S.append(_hold(f"{'RIGHT' if side == 'r' else 'LEFT'}-ON-SHOULDER-{name}", "hand-body", side, at,
                           (0.0, 0.05, 0.05), (f"{side}_{point}", f"{other}_shoulder"),
                           f"{'right' if side == 'r' else 'left'} {name.lower()} on the other shoulder"))
    left_fore = Arm("fist", KNUCKLE["index"], chest(0.10, -0.02, 0.30), v((1, RIGHT), (0.2, FWD)), DOWN)
    for frac, where in ((0.35, "NEAR-ELBOW"), (0.7, "NEAR-WRIST")):
        for name, shape, point, f, p in (("INDEX-TIP", "index", TIP["index"], v((1, DOWN), (0.3, LEFT)), BACK),
                                         ("PALM", "flat", PALM, v((1, LEFT), (0.2, FWD)), DOWN)):
            def at(off, frac=frac, shape=shape, point=point, f=f, p=p):
                return Arm(shape, point, At("arm", "forearm", out=frac, offset=(0.0, fa, 0.0), world=off), f, p)
            S.append(_hold(f"FOREARM-{where}-{name}", "hand-body", "r", at, (0.0, 0.06, 0.0),
                           (f"r_{point}", "l_forearm"), f"right {name.lower()} on the left forearm", other=left_fore))
    return S


def _hands():
    S = []
    for finger in ("thumb", "middle", "ring", "pinky"):
        tip = TIP.get(finger, f"carpal_distal_phalanx_{_DIGIT[finger]}_tip")
        S.append(two_hands(f"TIPS-{finger.upper()}", "synthetic",
                           Arm("open", tip, chest(0.05, 0.08, 0.32), v((1, UP), (1, RIGHT)), v((1, BACK), (0.3, RIGHT))),
                           "open", tip, tip, v((1, UP), (1, LEFT)), v((1, BACK), (0.3, LEFT)),
                           approach=(-0.05, 0.0, 0.0), how=f"the {finger} tips of the open hands meet"))
    for finger in ("index", "middle"):
        pad = f"distal_phalanx_{_DIGIT[finger]}_pad_pt"
        S.append(two_hands(f"PADS-{finger.upper()}", "synthetic",
                           Arm("flat", pad, chest(0.05, 0.06, 0.30), v((1, UP), (0.3, RIGHT)), RIGHT),
                           "flat", pad, pad, v((1, UP), (0.3, LEFT)), LEFT, approach=(-0.05, 0.0, 0.0),
                           how=f"the {finger} finger pads press together"))
    for finger in ("middle", "ring", "pinky"):
        tip = f"carpal_distal_phalanx_{_DIGIT[finger]}_tip"
        S.append(two_hands(f"COUNT-{finger.upper()}", "synthetic",
                           Arm("open", tip, chest(0.06, 0.02, 0.30), v((1, UP), (0.5, RIGHT)), BACK),
                           "index", TIP["index"], tip, v((1, LEFT), (0.3, DOWN)), DOWN,
                           approach=(-0.05, 0.03, 0.0), how=f"the right index tip touches the left {finger} tip"))
    for lp, name in (("thenar_pt", "THENAR"), ("hypothenar_pt", "HYPOTHENAR"), ("palm_centre_pt", "PALM")):
        S.append(two_hands(f"TIP-ON-LEFT-{name}", "synthetic",
                           Arm("flat", lp, chest(0.06, 0.0, 0.30), v((1, FWD), (0.4, RIGHT)), UP),
                           "index", TIP["index"], lp, v((1, DOWN), (0.4, LEFT)), BACK, approach=(0.0, 0.06, 0.0),
                           taps=2, how=f"the right index tip taps the left {name.lower()} twice"))
    S.append(two_hands("PALM-ON-BACK", "synthetic",
                       Arm("flat", BACKHAND, chest(0.04, 0.0, 0.30), v((1, FWD), (0.3, RIGHT)), DOWN),
                       "flat", PALM, BACKHAND, v((1, FWD), (0.3, LEFT)), DOWN, approach=(0.0, 0.06, 0.0),
                       how="the right palm rests on the back of the left hand"))
    S.append(two_hands("THUMB-ON-INDEX", "synthetic",
                       Arm("l", TIP["index"], chest(0.05, 0.06, 0.32), v((1, UP), (0.5, RIGHT)), BACK),
                       "l", TIP["thumb"], TIP["index"], v((1, UP), (0.5, LEFT)), BACK, approach=(-0.05, 0.0, 0.0),
                       how="the right thumb tip touches the left index tip"))
    return S


def pinch_shapes(joe) -> dict:
    """{name: {dof suffix: degrees}}: the thumb tip (or pad) meets a finger's tip (or pad), solved by FK."""
    from .fksolve import close_fingers
    out = {}
    for finger in FINGERS:
        d = _DIGIT[finger]
        for kind, a, b in (("tip", "carpal_distal_phalanx_1_tip", f"carpal_distal_phalanx_{d}_tip"),
                           ("pad", "distal_phalanx_1_pad_pt", f"distal_phalanx_{d}_pad_pt")):
            q = handshapes.apply_shape(np.zeros(N_DOF), "r", "open")
            dofs = ("thumb1_flexion", "thumb1_abduction", "thumb1_roll", "thumb2_flexion", "thumb3_flexion",
                    f"{finger}1_flexion", f"{finger}2_flexion", f"{finger}3_flexion")
            q, gap = close_fingers(joe, q, "r", a, b, dofs)
            if gap > 1e-3:
                continue
            from ..model.skeleton import DOF_INDEX
            out[f"o-{finger}-{kind}"] = {k: round(float(np.degrees(q[DOF_INDEX[f"r_{k}"]])), 2)
                                         for k in handshapes.SHAPES["open"]}
    return out


def _pinches(shapes):
    S = []
    for name in shapes:
        _, finger, kind = name.split("-")
        d = _DIGIT[finger]
        a = "carpal_distal_phalanx_1_tip" if kind == "tip" else "distal_phalanx_1_pad_pt"
        b = f"carpal_distal_phalanx_{d}_tip" if kind == "tip" else f"distal_phalanx_{d}_pad_pt"
        for side, dx in (("r", -0.12), ("l", 0.12)):
            f, p = (v((1, UP), (0.3, FWD)), v((1, FWD), (0.5, LEFT if side == "r" else RIGHT)))
            arm = Arm(name, PALM, chest(dx, 0.05, 0.32), f, p)
            S.append(Sign(f"PINCH-{finger.upper()}-{kind.upper()}-{'RIGHT' if side == 'r' else 'LEFT'}",
                          "synthetic", "finger-finger",
                          [Key(0.0), Key(0.35, **{side: arm}), Key(0.85, **{side: arm}), Key(1.25)],
                          [Contact(0.35, 0.85, f"{side}_{a}", f"{side}_{b}")],
                          f"{'right' if side == 'r' else 'left'} thumb {kind} meets the {finger} {kind}"))
    return S


def _strokes(joe):
    S = []
    I = TIP["index"]
    paths = (("CHEEK", "r_cheek_pt", [(0.0, 0.02 * k, 0.0) for k in (1, 0, -1, -2)]),
             ("FOREHEAD", "glabella_pt", [(0.02 * k, 0.015, 0.0) for k in (-2, -1, 0, 1, 2)]),
             ("CHIN", "menton_pt", [(0.015 * k, 0.0, 0.0) for k in (-2, -1, 0, 1, 2)]),
             ("CROWN", "skull_vertex_pt", [(0.0, 0.0, 0.025 * k) for k in (2, 1, 0, -1)]))
    for name, pt, offs in paths:
        f, p = _orient(joe, pt, "tip")
        keys, t = [Key(0.0)], 0.35
        keys.append(Key(t, r=Arm("index", I, At("head", pt, out=0.05, offset=offs[0], surface=True), f, p)))
        t = 0.55
        for off in offs:
            keys.append(Key(t, r=Arm("index", I, At("head", pt, offset=off, surface=True), f, p)))
            t += 0.12
        keys += [Key(t + 0.15, r=Arm("index", I, At("head", pt, out=0.05, offset=offs[-1], surface=True), f, p)),
                 Key(t + 0.5)]
        S.append(Sign(f"STROKE-{name}", "synthetic", "hand-head", keys,
                      [Contact(0.55, t - 0.12, f"r_{I}", "head surface")],
                      f"right index fingertip strokes along the {name.lower()}"))
    left_fore = Arm("fist", KNUCKLE["index"], chest(0.10, -0.02, 0.30), v((1, RIGHT), (0.2, FWD)), DOWN)
    fa = float(joe.body["forearm_radius"])
    keys, t = [Key(0.0)], 0.55
    keys.append(Key(0.35, r=Arm("index", I, At("arm", "forearm", out=0.8, offset=(0.0, fa + 0.05, 0.0)),
                                v((1, DOWN), (0.3, LEFT)), BACK), l=left_fore))
    for frac in (0.8, 0.6, 0.4, 0.2):
        keys.append(Key(t, r=Arm("index", I, At("arm", "forearm", out=frac, offset=(0.0, fa, 0.0)),
                                 v((1, DOWN), (0.3, LEFT)), BACK), l=left_fore))
        t += 0.12
    keys += [Key(t + 0.15, r=Arm("index", I, At("arm", "forearm", out=0.2, offset=(0.0, fa + 0.05, 0.0)),
                                 v((1, DOWN), (0.3, LEFT)), BACK), l=left_fore), Key(t + 0.5)]
    S.append(Sign("STROKE-FOREARM", "synthetic", "hand-body", keys, [Contact(0.55, t - 0.12, f"r_{I}", "l_forearm")],
                  "right index fingertip strokes up the left forearm from wrist to elbow"))
    keys, t = [Key(0.0)], 0.55
    a0 = _torso_front(joe, -0.04, 0.10, out=0.05)
    keys.append(Key(0.35, r=Arm("flat", PALM, a0, v((1, UP), (0.6, LEFT)), BACK)))
    for dy in (0.10, 0.05, 0.0, -0.05):
        keys.append(Key(t, r=Arm("flat", PALM, _torso_front(joe, -0.04, dy), v((1, UP), (0.6, LEFT)), BACK)))
        t += 0.12
    keys += [Key(t + 0.15, r=Arm("flat", PALM, _torso_front(joe, -0.04, -0.05, out=0.05), v((1, UP), (0.6, LEFT)), BACK)),
             Key(t + 0.5)]
    S.append(Sign("STROKE-CHEST", "synthetic", "hand-body", keys, [Contact(0.55, t - 0.12, f"r_{PALM}", "chest")],
                  "right palm strokes down the chest"))
    return S


def _near(joe):
    S = []
    I = TIP["index"]
    for pt in ("skull_vertex_pt",) + _FRONT + ("r_tragion_pt", "r_cheek_pt"):
        for gap in (0.02, 0.035, 0.05):
            f, p = _orient(joe, pt, "tip")
            S.append(hover_head(f"NEAR-{_short(pt)}-{int(gap * 1000)}MM", "synthetic", "index", I, pt, f, p, gap,
                                lead=pt == "skull_vertex_pt",
                                how=f"right index fingertip stops {gap * 100:g} cm from the {_short(pt).lower()}"))
    for name, lp, rp, shape, gap in (("THUMBS", TIP["thumb"], TIP["thumb"], "l", (0.0, 0.0, 0.03)),
                                     ("INDEX-TIPS-3CM", TIP["index"], TIP["index"], "index", (0.0, -0.03, 0.0))):
        S.append(two_hands(f"NEAR-{name}", "synthetic",
                           Arm(shape, lp, chest(0.05, 0.06, 0.32), v((1, UP), (0.6, RIGHT)), BACK),
                           shape, rp, lp, v((1, UP), (0.6, LEFT)), BACK, gap=gap, approach=(-0.05, 0.0, 0.0),
                           cls="near-miss", how=f"the {name.lower()} stop 3 cm apart"))
    for dy, where in ((0.08, "UPPER"), (-0.04, "MIDDLE")):
        def at(off, dy=dy):
            a = _torso_front(joe, -0.06, dy, out=0.03)
            return Arm("flat", PALM, At(a.kind, a.name, offset=a.offset, world=off), v((1, UP), (0.6, LEFT)), BACK)
        S.append(_hold(f"NEAR-CHEST-{where}", "near-miss", "r", at, (0.0, 0.0, 0.05), None,
                       f"right palm stops 3 cm in front of the {where.lower()} chest"))
    return S


def _controls():
    S = []
    for k, shape in enumerate(("index", "v", "w", "l", "open", "flat", "fist", "thumb_up", "cupped", "claw", "hook")):
        dx = -0.18 + 0.03 * (k % 3)
        for low, (y0, y1, z1, what) in enumerate(((0.05 + 0.02 * (k % 2), 0.12, 0.40, "RAISE"),
                                                  (-0.12, -0.08, 0.42, "PUSH"))):
            f = v((1, UP), (0.2 * (k % 3), FWD)) if not low else v((1, FWD), (0.3 * (k % 2), UP))
            p = v((1, FWD), (0.5 * (k % 2), LEFT)) if not low else v((1, LEFT), (0.4, DOWN))
            arm = Arm(shape, PALM, chest(dx, y0, 0.35), f, p)
            moved = Arm(shape, PALM, chest(dx, y1, z1), f, p)
            S.append(Sign(f"SHAPE-{shape.upper().replace('_', '-')}-{what}", "synthetic", "none",
                          [Key(0.0), Key(0.35, r=arm), Key(0.6, r=moved), Key(1.0)], [],
                          f"right hand shape '{shape}' {'raised in front of the shoulder' if not low else 'pushed forward low'}"))
    return S


def large_signs() -> list:
    """Every word of the large library on Joe: the bundled words first, then the generated ones.

    Registers the solved pinch shapes in :data:`core.authoring.handshapes.SHAPES`
    (solved once per process).
    """
    return list(_large_signs())


@lru_cache(maxsize=1)
def _large_signs() -> tuple:
    joe = get_character("Joe")
    shapes = pinch_shapes(joe)
    handshapes.SHAPES.update(shapes)
    return tuple(list(SIGNS) + _head_touches(joe) + _both_head(joe) + _body(joe) + _hands()
                 + _pinches(shapes) + _strokes(joe) + _near(joe) + _controls())


def penetrates(joe, clip, limit=0.005) -> bool:
    """Whether a hand point or finger segment of ``clip`` enters Joe's head or torso deeper than ``limit`` m."""
    from ..evaluation.penetration import penetration
    d = penetration(joe, forward(joe, clip.dof))
    return bool(d["head"].max() > limit or d["torso"].max() > limit)
