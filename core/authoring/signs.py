"""The words of the bundled standard library, written as keyframes on Joe.

In the spirit of the Chinese Sign Language examples of Ge et al. (2005):
HUMAN, EYE, RECTANGLE, HEART, NOSE, HEAD, TONGUE, FIGHT, HESITATE and BLESS,
and more words so that every kind of contact that carries meaning is covered:
the hand at each head region, hand-hand contacts of many kinds, near misses
(the hand stops a few centimetres from a point; EYE / NOSE / LOOK and CHIN /
MOUTH are minimal pairs) and signs without contact as controls.  These are
synthetic signs for testing a retargeting method, not a dictionary of any
real sign language (see ``docs/library.md``).

World directions used in the specs (the character faces +Z, its left is +X):
``UP``, ``DOWN``, ``FWD`` (away from the signer), ``BACK`` (towards the signer),
``LEFT`` (signer's left), ``RIGHT``.
"""

from __future__ import annotations

from .keyframes import Arm, At, Contact, Key, Sign

UP, DOWN = (0.0, 1.0, 0.0), (0.0, -1.0, 0.0)
FWD, BACK = (0.0, 0.0, 1.0), (0.0, 0.0, -1.0)
LEFT, RIGHT = (1.0, 0.0, 0.0), (-1.0, 0.0, 0.0)


def v(*parts):
    """Sum of direction tuples with weights: v((1, UP), (0.5, FWD))."""
    out = [0.0, 0.0, 0.0]
    for w, d in parts:
        for k in range(3):
            out[k] += w * d[k]
    return tuple(out)


def away(length, *parts):
    """A world offset of ``length`` metres along the unit direction v(*parts)."""
    d = v(*parts)
    n = sum(c * c for c in d) ** 0.5
    return tuple(length * c / n for c in d)


TIP = {"thumb": "carpal_distal_phalanx_1_tip", "index": "carpal_distal_phalanx_2_tip",
       "middle": "carpal_distal_phalanx_3_tip"}
PAD = {"index": "distal_phalanx_2_pad_pt"}
KNUCKLE = {"index": "metacarpal_phalanx_2_pt", "middle": "metacarpal_phalanx_3_pt"}
PALM, BACKHAND = "palm_centre_pt", "back_of_hand_pt"
REST = Arm()


def _head(name, out=0.0):
    return At("head", name, out=out)


def touch_head(gloss, meaning, shape, point, head_pt, fingers, palm, side="r", taps=1,
               how="", then=None, then_contact=None):
    """Approach, touch (once or tapping twice), release: hand point ``point`` at head point ``head_pt``.

    ``then``: optional extra arm pose after the contact (e.g. DEAF moves on to
    the mouth); ``then_contact`` its head point for the contact list.
    """
    full = f"{side}_{point}"

    def arm(out):
        return Arm(shape, point, _head(head_pt, out), fingers, palm)

    def key(t, a):
        return Key(t, r=a) if side == "r" else Key(t, l=a)

    keys = [key(0.0, REST), key(0.35, arm(0.06)), key(0.55, arm(0.0))]
    contacts = [Contact(0.55, 0.85 if taps == 1 else 0.65, full, head_pt)]
    if taps == 1:
        keys += [key(0.85, arm(0.0))]
    else:
        keys += [key(0.65, arm(0.0)), key(0.8, arm(0.025)), key(0.95, arm(0.0)), key(1.05, arm(0.0))]
        contacts.append(Contact(0.95, 1.05, full, head_pt))
    t = keys[-1].t
    if then is not None:
        keys += [key(t + 0.3, then), key(t + 0.5, then)]
        if then_contact:
            contacts.append(Contact(t + 0.3, t + 0.5, f"{side}_{then.point}", then_contact))
        t += 0.5
        last = Arm(then.shape, then.point, At("head", then.at.name, out=0.06), then.fingers, then.palm)
    else:
        last = arm(0.06)
    keys += [key(t + 0.2, last), key(t + 0.55, REST)]
    return Sign(gloss, meaning, "hand-head", keys, contacts, how)


def hover_head(gloss, meaning, shape, point, head_pt, fingers, palm, gap, moves=(), lead=False, how=""):
    """Near miss: the hand stops ``gap`` metres out from a head point, optional small moves (world offsets).

    ``lead``: an extra key 15 cm out at 0.2 s, for hands that would otherwise
    brush the head on their way up.
    """
    def arm(out, off=(0.0, 0.0, 0.0)):
        return Arm(shape, point, At("head", head_pt, out=out, offset=off), fingers, palm)

    keys = [Key(0.0)] + ([Key(0.2, r=arm(gap + 0.15))] if lead else [])
    keys += [Key(0.35, r=arm(gap + 0.06)), Key(0.55, r=arm(gap)), Key(0.75, r=arm(gap))]
    t = 0.75
    for off in moves:
        t += 0.15
        keys.append(Key(t, r=arm(gap, off)))
    if moves:
        t += 0.15
        keys.append(Key(t, r=arm(gap)))
    keys += [Key(t + 0.25, r=arm(gap + 0.08)), Key(t + 0.6)]
    return Sign(gloss, meaning, "near-miss", keys, [], how)


def chest(dx, dy, dz):
    """A target relative to the chest joint (vl1), world offset in metres."""
    return At("body", "vl1", offset=(dx, dy, dz))


def two_hands(gloss, meaning, left: Arm, right_shape, right_point, left_point, fingers, palm,
              gap=(0.0, 0.0, 0.0), approach=(0.0, 0.0, 0.0), taps=1, cls="hand-hand",
              moves=(), how=""):
    """Hand-hand: the left hand is posed first, then the right hand point reaches ``left_point``.

    ``gap`` (left wrist frame, m) is the offset of the right point's target from
    the left point (zero for a contact); ``approach`` the world offset (m) of the
    approach and release keys, pointing away from the contact along the way
    the right hand comes in; ``moves``: world offsets of both hands after the
    contact (shaking, lifting), the contact kept.
    """
    a = f"r_{right_point}"
    b = f"l_{left_point}"

    def right(off):
        return Arm(right_shape, right_point, At("hand", left_point, offset=gap, world=off), fingers, palm)

    def left_at(off):
        at = left.at
        o = tuple(at.offset[k] + off[k] for k in range(3))
        return Arm(left.shape, left.point, At(at.kind, at.name, at.out, o), left.fingers, left.palm)

    zero = (0.0, 0.0, 0.0)
    keys = [Key(0.0), Key(0.35, r=right(approach), l=left), Key(0.55, r=right(zero), l=left)]
    contacts = [Contact(0.55, 0.75, a, b)]
    t = 0.75
    keys.append(Key(t, r=right(zero), l=left))
    for _ in range(taps - 1):
        lift = tuple(0.4 * c for c in approach)
        keys += [Key(t + 0.15, r=right(lift), l=left), Key(t + 0.3, r=right(zero), l=left),
                 Key(t + 0.4, r=right(zero), l=left)]
        contacts.append(Contact(t + 0.3, t + 0.4, a, b))
        t += 0.4
    for off in moves:
        t += 0.15
        keys.append(Key(t, r=right(zero), l=left_at(off)))
        contacts.append(Contact(t, t, a, b))
    if moves:
        t += 0.15
        keys.append(Key(t, r=right(zero), l=left))
    keys += [Key(t + 0.2, r=right(approach), l=left), Key(t + 0.55)]
    if cls != "hand-hand":
        contacts = []
    return Sign(gloss, meaning, cls, keys, contacts, how)


def free(gloss, meaning, keys_r, keys_l=None, dt=0.2, how=""):
    """No contact: right (and left) arm poses at successive key times, from and back to rest."""
    keys = [Key(0.0)]
    n = len(keys_r)
    for k in range(n):
        keys.append(Key(0.35 + k * dt, r=keys_r[k], l=keys_l[k] if keys_l else REST))
    keys.append(Key(0.35 + (n - 1) * dt + 0.4))
    return Sign(gloss, meaning, "none", keys, [], how)


def _signs():
    S = []
    T, I, M = TIP["thumb"], TIP["index"], TIP["middle"]
    # ---------------- hand-head contacts ----------------
    S.append(touch_head("HEAD", "head", "flat", PALM, "skull_vertex_pt", v((1, LEFT), (1, FWD)), DOWN,
                        taps=2, how="right flat palm pats the top of the head twice"))
    S.append(touch_head("THINK", "to think", "index", I, "glabella_pt", v((1, BACK), (0.3, UP)), DOWN,
                        how="right index fingertip touches the forehead"))
    S.append(touch_head("KNOW", "to know", "flat", M, "glabella_pt", v((1, BACK), (0.2, LEFT)), v((1, BACK), (1, DOWN)),
                        taps=2, how="right flat hand taps the forehead twice with the middle fingertip"))
    S.append(touch_head("FATHER", "father", "open", T, "glabella_pt", v((1, UP), (0.3, LEFT)), LEFT,
                        how="right open hand, thumb tip on the forehead"))
    S.append(touch_head("EYE", "eye", "index", I, "r_eye_pt", v((1, BACK), (0.3, UP), (0.2, LEFT)), DOWN,
                        how="right index fingertip touches the right eye (paper, Fig. 1)"))
    S.append(touch_head("NOSE", "nose", "index", I, "pronasale_pt", v((1, BACK), (0.3, UP), (0.2, LEFT)), DOWN,
                        how="right index fingertip touches the nose tip (minimal pair with EYE)"))
    S.append(touch_head("MOUTH", "mouth", "index", I, "stomion_pt", v((1, BACK), (0.2, UP), (0.2, LEFT)), DOWN,
                        how="right index fingertip touches the lips (minimal pair with CHIN)"))
    S.append(touch_head("TONGUE", "tongue", "index", I, "stomion_pt", v((1, BACK), (0.2, UP), (0.2, LEFT)), DOWN,
                        then=Arm("index", I, At("head", "stomion_pt", out=0.12, offset=(0.0, -0.08, 0.0)),
                                 v((1, FWD), (0.3, DOWN)), v((1, DOWN), (0.3, BACK))),
                        how="right index fingertip touches the lips, then points forward and down, out of the mouth"))
    S.append(touch_head("CHIN", "chin", "index", I, "menton_pt", v((1, BACK), (0.5, UP), (0.2, LEFT)), DOWN,
                        how="right index fingertip touches the chin"))
    S.append(touch_head("MOTHER", "mother", "open", T, "menton_pt", v((1, UP), (0.3, LEFT)), LEFT,
                        taps=2, how="right open hand taps the chin twice with the thumb tip"))
    S.append(touch_head("EAR", "ear", "index", I, "r_tragion_pt", v((1, LEFT), (0.3, UP)), DOWN,
                        how="right index fingertip touches the right ear"))
    S.append(touch_head("DEAF", "deaf", "index", I, "r_tragion_pt", v((1, LEFT), (0.3, UP)), DOWN,
                        then=Arm("index", I, At("head", "stomion_pt"), v((1, BACK), (0.2, UP), (0.2, LEFT)), DOWN),
                        then_contact="stomion_pt",
                        how="right index fingertip touches the right ear, then the mouth"))
    S.append(touch_head("CHEEK", "cheek", "index", I, "r_cheek_pt", v((1, BACK), (0.4, LEFT)), DOWN,
                        how="right index fingertip touches the right cheek"))
    S.append(touch_head("SLEEP", "to sleep", "flat", PALM, "r_cheek_pt", v((1, UP), (0.2, BACK)), LEFT,
                        how="right flat palm rests on the right cheek"))
    S.append(touch_head("EARRING", "earring", "pinch", I, "l_tragion_pt", v((1, RIGHT), (0.3, UP)), DOWN,
                        side="l", taps=2, how="left pinching hand taps the left ear lobe twice"))
    # ---------------- hand-hand contacts ----------------
    S.append(two_hands("HUMAN", "human, person (人)",
                       Arm("index", I, chest(0.03, 0.06, 0.32), v((1, UP), (0.6, RIGHT)), BACK),
                       "index", I, I, v((1, UP), (0.6, LEFT)), BACK, approach=away(0.05, (1, DOWN), (0.6, RIGHT)),
                       how="the index fingertips meet in an inverted V (paper, Fig. 1)"))
    rect_l = Arm("l", I, chest(0.02, 0.10, 0.32), v((1, UP), (0.3, RIGHT)), FWD)
    S.append(Sign("RECTANGLE", "rectangle", "hand-hand", [
        Key(0.0),
        Key(0.3, l=rect_l, r=Arm("l", I, At("hand", I, offset=(0.0, 0.0, 0.04)), v((1, UP), (0.3, LEFT)), FWD)),
        Key(0.45, l=rect_l, r=Arm("l", I, At("hand", I), v((1, UP), (0.3, LEFT)), FWD)),
        Key(0.6, l=rect_l, r=Arm("l", I, At("hand", I), v((1, UP), (0.3, LEFT)), FWD)),
        Key(0.9, l=Arm("l", I, chest(0.14, 0.10, 0.32), UP, FWD), r=Arm("l", I, chest(-0.14, 0.10, 0.32), UP, FWD)),
        Key(1.2, l=Arm("l", I, chest(0.14, -0.04, 0.32), UP, FWD), r=Arm("l", I, chest(-0.14, -0.04, 0.32), UP, FWD)),
        Key(1.45, l=Arm("l", T, chest(0.015, -0.06, 0.32), v((1, UP), (0.3, RIGHT)), FWD),
            r=Arm("l", T, At("hand", T), v((1, UP), (0.3, LEFT)), FWD)),
        Key(1.6, l=Arm("l", T, chest(0.015, -0.06, 0.32), v((1, UP), (0.3, RIGHT)), FWD),
            r=Arm("l", T, At("hand", T), v((1, UP), (0.3, LEFT)), FWD)),
        Key(1.9)],
        [Contact(0.45, 0.6, f"r_{I}", f"l_{I}"), Contact(1.45, 1.6, f"r_{T}", f"l_{T}")],
        "L hands: index fingertips meet, trace the top and sides of a rectangle, the thumb tips meet at the bottom"))
    S.append(two_hands("HEART", "heart",
                       Arm("l", I, chest(0.02, 0.02, 0.30), v((1, DOWN), (0.8, RIGHT)), FWD),
                       "l", I, I, v((1, DOWN), (0.8, LEFT)), FWD, approach=away(0.05, (1, UP), (0.8, RIGHT)),
                       how="L hands bent into a heart: index fingertips touch, thumbs point down"))
    S.append(two_hands("BLESS", "to bless, to wish well (salute)",
                       Arm("flat", PALM, chest(0.0, 0.02, 0.30), v((1, UP), (0.5, RIGHT)), v((1, RIGHT), (0.3, BACK))),
                       "fist", KNUCKLE["middle"], PALM, v((1, LEFT), (0.3, FWD)), BACK,
                       approach=away(0.05, (1, RIGHT)),
                       moves=((0.0, 0.03, 0.0), (0.0, -0.01, 0.0), (0.0, 0.03, 0.0)),
                       how="the left palm covers the right fist's knuckles, both shaken (palm-fist salute)"))
    S.append(two_hands("FIGHT", "to fight",
                       Arm("fist", KNUCKLE["index"], chest(0.05, 0.02, 0.32), FWD, LEFT),
                       "fist", KNUCKLE["index"], KNUCKLE["index"], FWD, RIGHT, approach=away(0.08, (1, RIGHT)),
                       taps=2, how="the fists, backs facing, knock their index knuckles together twice"))
    S.append(two_hands("SUPPORT", "to support, to help",
                       Arm("flat", PALM, chest(0.02, -0.08, 0.32), v((1, FWD), (0.3, RIGHT)), UP),
                       "thumb_up", "hypothenar_pt", PALM, FWD, LEFT, approach=away(0.05, (1, UP)),
                       moves=((0.0, 0.06, 0.0), (0.0, 0.10, 0.0)),
                       how="the right fist rests on the left palm (hypothenar down), both lift"))
    S.append(two_hands("HIT", "to hit",
                       Arm("flat", PALM, chest(0.04, 0.02, 0.32), v((1, UP), (0.4, FWD)), RIGHT),
                       "fist", KNUCKLE["index"], PALM, v((1, LEFT), (0.3, FWD)), BACK,
                       approach=away(0.08, (1, RIGHT)), taps=2,
                       how="the right fist strikes the left palm with its knuckles, twice"))
    S.append(two_hands("ARREST", "to arrest (crossed wrists)",
                       Arm("fist", "palmar_wrist_pt", chest(-0.02, 0.0, 0.30), v((1, FWD), (0.8, RIGHT)), DOWN),
                       "fist", "palmar_wrist_pt", "radial_styloid_pt", v((1, FWD), (0.8, LEFT)), DOWN,
                       approach=away(0.06, (1, UP)),
                       how="both fists, the wrists cross: the right palmar wrist on the thumb side of the left wrist"))
    write_l = Arm("flat", PALM, chest(0.02, -0.06, 0.30), v((1, FWD), (0.3, RIGHT)), UP)
    wr = [Arm("index", I, At("hand", PALM, offset=(0.0, off, 0.0)), v((1, DOWN), (0.5, FWD)), BACK)
          for off in (0.015, 0.0, -0.015, -0.03)]
    S.append(Sign("WRITE", "to write", "hand-hand", [
        Key(0.0), Key(0.35, l=write_l, r=Arm("index", I, At("hand", PALM, offset=(-0.05, 0.02, 0.0)),
                                             v((1, DOWN), (0.5, FWD)), BACK)),
        Key(0.55, l=write_l, r=wr[0]), Key(0.65, l=write_l, r=wr[1]), Key(0.75, l=write_l, r=wr[2]),
        Key(0.85, l=write_l, r=wr[3]), Key(0.95, l=write_l, r=wr[3]),
        Key(1.15, l=write_l, r=Arm("index", I, At("hand", PALM, offset=(-0.05, -0.03, 0.0)),
                                   v((1, DOWN), (0.5, FWD)), BACK)),
        Key(1.5)],
        [Contact(0.65, 0.65, f"r_{I}", f"l_{PALM}")],
        "the right index fingertip writes a line along the left palm, through its centre"))
    S.append(two_hands("SKIN", "skin",
                       Arm("flat", BACKHAND, chest(0.03, -0.04, 0.30), v((1, FWD), (0.4, RIGHT)), DOWN),
                       "index", I, BACKHAND, v((1, DOWN), (0.4, FWD)), BACK, approach=away(0.05, (1, UP)),
                       taps=2, how="the right index fingertip taps the back of the left hand twice"))
    count_l = Arm("open", PALM, chest(0.08, 0.06, 0.30), v((1, UP), (0.3, RIGHT)), v((1, BACK), (0.5, RIGHT)))
    S.append(two_hands("FIRST", "first", count_l, "index", I, T, v((1, LEFT), (0.3, UP)), DOWN,
                       approach=away(0.05, (1, RIGHT)), how="the right index fingertip touches the left thumb tip"))
    S.append(two_hands("SECOND", "second", count_l, "index", I, I, v((1, LEFT), (0.3, UP)), DOWN,
                       approach=away(0.05, (1, RIGHT)), how="the right index fingertip touches the left index fingertip"))
    S.append(two_hands("FRIEND", "friend",
                       Arm("hook", PAD["index"], chest(0.03, 0.04, 0.32), RIGHT, UP),
                       "hook", PAD["index"], PAD["index"], LEFT, DOWN, approach=away(0.05, (1, UP)),
                       how="the hooked index fingers link, pad to pad"))
    S.append(two_hands("CLAP", "to applaud",
                       Arm("flat", PALM, chest(0.04, 0.04, 0.30), v((1, UP), (0.6, FWD)), RIGHT),
                       "flat", PALM, PALM, v((1, UP), (0.6, FWD)), LEFT,
                       approach=away(0.08, (1, RIGHT)), taps=2, how="the flat palms meet twice"))
    S.append(two_hands("HOUSE", "house",
                       Arm("flat", M, chest(0.02, 0.12, 0.30), v((1, UP), (0.8, RIGHT)), v((1, RIGHT), (0.5, DOWN))),
                       "flat", M, M, v((1, UP), (0.8, LEFT)), v((1, LEFT), (0.5, DOWN)), approach=away(0.05, (1, DOWN), (0.8, RIGHT)),
                       how="the middle fingertips of the flat hands meet as a roof"))
    # ---------------- near misses ----------------
    S.append(hover_head("LOOK", "to look", "index", I, "r_eye_pt", v((1, BACK), (0.3, UP), (0.2, LEFT)), DOWN, 0.045,
                        how="right index fingertip stops 4.5 cm in front of the right eye (near miss of EYE)"))
    S.append(hover_head("SMELL", "to smell", "flat", PALM, "pronasale_pt", UP, BACK, 0.04,
                        moves=((0.0, 0.015, 0.0), (0.0, -0.015, 0.0)),
                        how="right flat palm fans 4 cm in front of the nose"))
    S.append(hover_head("SAY", "to say", "index", I, "stomion_pt", v((1, BACK), (0.2, UP), (0.2, LEFT)), DOWN, 0.03,
                        moves=((0.015, 0.0, 0.0), (0.0, -0.015, 0.0), (-0.015, 0.0, 0.0)),
                        how="right index fingertip circles 3 cm in front of the mouth (near miss of MOUTH)"))
    S.append(hover_head("DREAM", "to dream", "index", I, "glabella_pt", v((1, BACK), (0.3, UP)), DOWN, 0.03,
                        moves=((0.0, 0.02, 0.01),),
                        how="right index fingertip stops 3 cm from the forehead (near miss of THINK)"))
    S.append(hover_head("HESITATE", "to hesitate", "flat", M, "menton_pt", v((1, BACK), (0.4, LEFT)), DOWN, 0.03,
                        moves=((0.02, 0.0, 0.0), (-0.02, 0.0, 0.0), (0.02, 0.0, 0.0)),
                        how="right flat hand rocks 3 cm below the chin without touching (near miss of CHIN)"))
    S.append(hover_head("LISTEN", "to listen", "cupped", PALM, "r_tragion_pt", v((1, UP), (0.3, FWD)), LEFT, 0.03,
                        lead=True,
                        how="right cupped hand held 3 cm beside the right ear (near miss of EAR)"))
    S.append(two_hands("NEAR", "near, close to",
                       Arm("flat", PALM, chest(0.05, 0.04, 0.30), v((1, UP), (0.6, FWD)), RIGHT),
                       "flat", PALM, PALM, v((1, UP), (0.6, FWD)), LEFT, gap=(-0.06, 0.0, 0.0),
                       approach=away(0.06, (1, RIGHT)), cls="near-miss",
                       how="the flat palms face each other 6 cm apart, the thumbs not touching (near miss of CLAP)"))
    S.append(two_hands("ALMOST", "almost",
                       Arm("index", I, chest(0.06, 0.04, 0.32), v((1, RIGHT), (0.2, UP)), BACK),
                       "index", I, I, v((1, LEFT), (0.2, UP)), BACK, gap=(0.0, -0.02, 0.0),
                       approach=away(0.05, (1, RIGHT)), cls="near-miss",
                       how="the index fingertips approach and stop 2 cm apart (near miss of SECOND)"))
    # ---------------- no contact (controls) ----------------
    sh = lambda dx, dy, dz: At("body", "shoulder", offset=(dx, dy, dz))  # noqa: E731
    S.append(free("HELLO", "hello", [Arm("open", PALM, sh(-0.12, 0.22, 0.18), UP, FWD),
                                     Arm("open", PALM, sh(-0.05, 0.22, 0.18), v((1, UP), (0.3, LEFT)), FWD),
                                     Arm("open", PALM, sh(-0.15, 0.22, 0.18), v((1, UP), (0.3, RIGHT)), FWD),
                                     Arm("open", PALM, sh(-0.08, 0.22, 0.18), UP, FWD)],
                  how="right open hand raised beside the head, waving"))
    S.append(free("GOOD", "good", [Arm("thumb_up", KNUCKLE["middle"], chest(-0.10, 0.05, 0.33), FWD, LEFT),
                                   Arm("thumb_up", KNUCKLE["middle"], chest(-0.10, 0.07, 0.38), FWD, LEFT)],
                  dt=0.4, how="right thumb up in front of the chest, pushed forward"))
    S.append(free("YOU", "you", [Arm("index", I, chest(-0.08, 0.10, 0.40), FWD, DOWN),
                                 Arm("index", I, chest(-0.06, 0.10, 0.48), FWD, DOWN)],
                  dt=0.35, how="right index points forward at the addressee"))
    S.append(free("BIG", "big", [Arm("open", PALM, chest(-0.16, 0.05, 0.32), v((1, UP), (0.5, FWD)), LEFT),
                                 Arm("open", PALM, chest(-0.32, 0.08, 0.28), v((1, UP), (0.5, FWD)), LEFT)],
                  [Arm("open", PALM, chest(0.16, 0.05, 0.32), v((1, UP), (0.5, FWD)), RIGHT),
                   Arm("open", PALM, chest(0.32, 0.08, 0.28), v((1, UP), (0.5, FWD)), RIGHT)],
                  dt=0.45, how="both open hands, palms facing, move far apart"))
    S.append(free("GO", "to go", [Arm("flat", PALM, chest(-0.10, 0.0, 0.25), FWD, LEFT),
                                  Arm("flat", PALM, chest(-0.10, 0.02, 0.45), FWD, LEFT)],
                  dt=0.4, how="right flat hand, palm left, moves forward"))
    S.append(free("UP", "up", [Arm("index", I, sh(-0.06, 0.20, 0.22), UP, FWD),
                               Arm("index", I, sh(-0.06, 0.28, 0.22), UP, FWD)],
                  dt=0.35, how="right index points up in front of the right shoulder"))
    S.append(free("RAIN", "rain", [Arm("claw", PALM, chest(-0.17, 0.22, 0.36), FWD, DOWN),
                                   Arm("claw", PALM, chest(-0.17, -0.05, 0.36), FWD, DOWN)],
                  [Arm("claw", PALM, chest(0.17, 0.22, 0.36), FWD, DOWN),
                   Arm("claw", PALM, chest(0.17, -0.05, 0.36), FWD, DOWN)],
                  dt=0.5, how="both clawed hands, palms down, move down in front of the body"))
    S.append(free("NO", "no", [Arm("index", I, chest(-0.08, 0.10, 0.35), UP, FWD),
                               Arm("index", I, chest(-0.03, 0.10, 0.35), v((1, UP), (0.3, LEFT)), FWD),
                               Arm("index", I, chest(-0.13, 0.10, 0.35), v((1, UP), (0.3, RIGHT)), FWD),
                               Arm("index", I, chest(-0.08, 0.10, 0.35), UP, FWD)],
                  dt=0.18, how="right index finger wags side to side"))
    for g, m, shape in (("ONE", "one", "index"), ("TWO", "two", "v"), ("THREE", "three", "w")):
        S.append(free(g, m, [Arm(shape, PALM, sh(-0.02, 0.05, 0.30), UP, FWD),
                             Arm(shape, PALM, sh(-0.02, 0.07, 0.32), UP, FWD)],
                      dt=0.35, how=f"right hand shape {shape!r} held up in front of the right shoulder, palm forward"))
    S.append(free("FLY", "to fly", [Arm("flat", PALM, sh(-0.30, 0.0, 0.05), RIGHT, DOWN),
                                    Arm("flat", PALM, sh(-0.30, 0.10, 0.05), RIGHT, DOWN),
                                    Arm("flat", PALM, sh(-0.30, -0.02, 0.05), RIGHT, DOWN)],
                  [Arm("flat", PALM, sh(0.30, 0.0, 0.05), LEFT, DOWN),
                   Arm("flat", PALM, sh(0.30, 0.10, 0.05), LEFT, DOWN),
                   Arm("flat", PALM, sh(0.30, -0.02, 0.05), LEFT, DOWN)],
                  dt=0.25, how="both flat hands, arms out to the sides, flap"))
    return S


SIGNS = _signs()
