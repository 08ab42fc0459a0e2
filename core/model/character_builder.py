"""Build characters from body measures, and the six bundled characters.

Proportions follow Winter (after Drillis & Contini) as fractions of stature,
phalanx lengths Buchholz et al. (1992) as fractions of hand length; see
``../shared/reference/kinematics-and-anatomy.md``.  ``build_character`` takes
measures in metres and places everything in the project's rest pose (arms
hanging, palms facing the thighs, thumbs forward), including the 55 sensitive
points, which sit on the drawn body surface: head points on the head
ellipsoid, finger points at the distal phalanges, palm points on the palm.

Regenerate the bundled files with ``python -m core.model.character_builder``.
"""

from __future__ import annotations

from dataclasses import dataclass, asdict
from pathlib import Path

import numpy as np

from .character import POINT_NAMES, Character, default_limits
from .skeleton import DIGITS, DOF_INDEX, JOINT_INDEX, JOINT_NAMES

# Buchholz et al. 1992: metacarpal, proximal, middle, distal (fraction of hand length)
PHALANX_FRACTIONS = {
    "thumb": (0.251, 0.196, 0.0, 0.158),
    "index": (0.374, 0.265, 0.143, 0.097),
    "middle": (0.373, 0.277, 0.170, 0.108),
    "ring": (0.336, 0.259, 0.165, 0.107),
    "pinky": (0.295, 0.206, 0.117, 0.093),
}
CARPAL_FRACTION = 0.072          # wrist centre to the base of the metacarpals
FINGER_RADIUS = {"thumb": 0.058, "index": 0.047, "middle": 0.048, "ring": 0.045, "pinky": 0.040}
FINGER_Z = {"index": 0.375, "middle": 0.125, "ring": -0.125, "pinky": -0.375}  # x palm width
THUMB_DIR_LEFT = np.array([-0.30, -1.0, 0.60])


@dataclass
class Measures:
    """Defining measures of a character, metres.  ``None`` means 'from stature'."""

    stature: float = 1.75
    shoulder_width: float | None = None   # between the shoulder joint centres
    upper_arm: float | None = None
    forearm: float | None = None
    hand: float | None = None             # wrist to middle fingertip
    head_height: float | None = None      # chin to vertex
    palm_width: float | None = None
    torso_depth: float | None = None

    def resolved(self) -> dict:
        H = self.stature
        d = asdict(self)
        d["shoulder_width"] = self.shoulder_width or 0.230 * H
        d["upper_arm"] = self.upper_arm or 0.186 * H
        d["forearm"] = self.forearm or 0.146 * H
        d["hand"] = self.hand or 0.108 * H
        d["head_height"] = self.head_height or 0.130 * H
        d["palm_width"] = self.palm_width or 0.47 * d["hand"]
        d["torso_depth"] = self.torso_depth or 0.125 * H
        return d


def _head_surface(centre, radii, x, y, bulge=0.0):
    """Point on the front of the head ellipsoid at lateral x, vertical y (relative)."""
    rx, ry, rz = radii
    s = max(1.0 - (x / rx) ** 2 - (y / ry) ** 2, 0.0)
    return centre + np.array([x, y, rz * np.sqrt(s) + bulge])


def build_character(name: str, m: Measures, description: str = "",
                    limit_overrides: dict | None = None) -> Character:
    """A character in the project rest pose from its measures."""
    r = m.resolved()
    H = r["stature"]
    hh = r["head_height"]
    Lh = r["hand"]
    w = r["palm_width"]
    thick = 0.15 * Lh
    J = {j: np.zeros(3) for j in JOINT_NAMES}
    # head ellipsoid: radius ry from the head height hh (vertex to menton is 1.86 ry)
    ry = hh / 1.93
    radii = np.array([0.70 * ry, ry, 0.84 * ry])
    top = H
    head_centre_y = top - ry
    chin_y = top - hh
    neck_len = 0.05 * H
    shoulder_y = chin_y - 0.045 * H - 0.10 * (hh - 0.13 * H)
    skull_y = head_centre_y - 0.62 * ry
    vc7_y = min(shoulder_y + 0.015 * H, skull_y - 0.35 * neck_len)
    root_y = shoulder_y - 0.29 * H
    chest_y = root_y + 0.19 * H
    J["HumanoidRoot"] = np.array([0.0, root_y, 0.0])
    J["vl1"] = np.array([0.0, chest_y - root_y, 0.0])
    J["vc7"] = np.array([0.0, vc7_y - chest_y, -0.01 * H])
    J["skullbase"] = np.array([0.0, skull_y - vc7_y, 0.012 * H])
    head_centre = np.array([0.0, head_centre_y - skull_y, 0.18 * radii[2]])
    half = r["shoulder_width"] / 2.0
    for side, sx in (("l", 1.0), ("r", -1.0)):
        def X(v):
            return np.array([sx * v[0], v[1], v[2]])
        J[f"{side}_shoulder"] = X([half, shoulder_y - chest_y, -0.005 * H])
        J[f"{side}_elbow"] = np.array([0.0, -r["upper_arm"], 0.0])
        J[f"{side}_wrist"] = np.array([0.0, -r["forearm"], 0.0])
        for digit in DIGITS:
            meta, prox, mid, dist = (f * Lh for f in PHALANX_FRACTIONS[digit])
            if digit == "thumb":
                d = THUMB_DIR_LEFT / np.linalg.norm(THUMB_DIR_LEFT)
                J[f"{side}_thumb1"] = X([-0.20 * thick, -0.09 * Lh, 0.30 * w])
                J[f"{side}_thumb2"] = X(d * meta)
                J[f"{side}_thumb3"] = X(d * prox)
            else:
                J[f"{side}_{digit}1"] = X([0.0, -(CARPAL_FRACTION * Lh + meta), FINGER_Z[digit] * w])
                J[f"{side}_{digit}2"] = np.array([0.0, -prox, 0.0])
                J[f"{side}_{digit}3"] = np.array([0.0, -mid, 0.0])
    offsets = np.array([J[j] for j in JOINT_NAMES])

    # ---- sensitive points -------------------------------------------------
    P = {}
    eye_y = 0.10 * ry
    P["skull_vertex_pt"] = ("skullbase", head_centre + np.array([0.0, ry, 0.0]))
    P["glabella_pt"] = ("skullbase", _head_surface(head_centre, radii, 0.0, eye_y + 0.22 * ry))
    for side, sx in (("l", 1.0), ("r", -1.0)):
        P[f"{side}_eye_pt"] = ("skullbase", _head_surface(head_centre, radii, sx * 0.36 * radii[0], eye_y, -0.004))
        ex = radii[0] * np.sqrt(1 - 0.05 ** 2)
        P[f"{side}_tragion_pt"] = ("skullbase", head_centre + np.array([sx * ex, -0.05 * ry, 0.0]))
        P[f"{side}_cheek_pt"] = ("skullbase", _head_surface(head_centre, radii, sx * 0.58 * radii[0], -0.30 * ry))
    P["pronasale_pt"] = ("skullbase", _head_surface(head_centre, radii, 0.0, -0.28 * ry, 0.20 * radii[2]))
    P["stomion_pt"] = ("skullbase", _head_surface(head_centre, radii, 0.0, -0.58 * ry))
    P["menton_pt"] = ("skullbase", _head_surface(head_centre, radii, 0.0, -0.86 * ry))

    for side, sx in (("l", 1.0), ("r", -1.0)):
        def X(v):
            return np.array([sx * v[0], v[1], v[2]])
        palmar = X([-1.0, 0.0, 0.0])   # palm faces the body's midline at rest
        for k, digit in enumerate(DIGITS, start=1):
            meta, prox, mid, dist = (f * Lh for f in PHALANX_FRACTIONS[digit])
            rad = FINGER_RADIUS[digit] * Lh / 2.0
            if digit == "thumb":
                d = X(THUMB_DIR_LEFT / np.linalg.norm(THUMB_DIR_LEFT))
                # the thumb pad faces across the palm (towards the fingers)
                pad_dir = X([-0.6, 0.0, -0.8])
                P[f"{side}_carpal_distal_phalanx_1_tip"] = (f"{side}_thumb3", d * dist)
                P[f"{side}_distal_phalanx_1_pad_pt"] = (f"{side}_thumb3", d * 0.55 * dist + pad_dir * rad)
                P[f"{side}_metacarpal_phalanx_1_pt"] = (f"{side}_thumb2", -palmar * rad * 1.1)
                continue
            down = np.array([0.0, -1.0, 0.0])
            P[f"{side}_carpal_distal_phalanx_{k}_tip"] = (f"{side}_{digit}3", down * dist)
            P[f"{side}_distal_phalanx_{k}_pad_pt"] = (f"{side}_{digit}3", down * 0.55 * dist + palmar * rad)
            mcp = J[f"{side}_{digit}1"]
            P[f"{side}_metacarpal_phalanx_{k}_pt"] = (f"{side}_wrist", mcp - palmar * (thick / 2.0))
        palm_len = (CARPAL_FRACTION + PHALANX_FRACTIONS["middle"][0]) * Lh
        P[f"{side}_palm_centre_pt"] = (f"{side}_wrist", np.array([0.0, -0.55 * palm_len, 0.0]) + palmar * thick / 2)
        P[f"{side}_back_of_hand_pt"] = (f"{side}_wrist", np.array([0.0, -0.55 * palm_len, 0.0]) - palmar * thick / 2)
        P[f"{side}_thenar_pt"] = (f"{side}_wrist", np.array([0.0, -0.35 * palm_len, 0.25 * w]) + palmar * thick / 2)
        P[f"{side}_hypothenar_pt"] = (f"{side}_wrist", np.array([0.0, -0.40 * palm_len, -0.33 * w]) + palmar * thick / 2)
        P[f"{side}_palmar_wrist_pt"] = (f"{side}_wrist", np.array([0.0, -0.03 * Lh, 0.0]) + palmar * thick / 2)
        fr = 0.016 * H   # half-width of the distal forearm
        wy = -r["forearm"] + 0.006 * H
        P[f"{side}_radial_styloid_pt"] = (f"{side}_elbow", np.array([0.0, wy, fr]))
        P[f"{side}_ulnar_styloid_pt"] = (f"{side}_elbow", np.array([0.0, wy, -fr]) - palmar * 0.3 * fr)

    pj = np.array([JOINT_INDEX[P[n][0]] for n in POINT_NAMES])
    po = np.array([P[n][1] for n in POINT_NAMES], dtype=np.float64)
    limits = default_limits()
    for k, (lo, hi) in (limit_overrides or {}).items():
        limits[DOF_INDEX[k]] = np.radians([lo, hi])

    body = {
        "head": {"centre": [round(float(v), 6) for v in head_centre],
                 "radii": [round(float(v), 6) for v in radii]},
        "neck_radius": round(0.030 * H * (hh / (0.13 * H)) ** 0.5, 6),
        "torso": {"width": round(r["shoulder_width"] * 1.05, 6),
                  "waist_width": round(r["shoulder_width"] * 0.80, 6),
                  "depth": round(r["torso_depth"], 6)},
        "upper_arm_radius": round(0.026 * H * (r["upper_arm"] / (0.186 * H)) ** 0.3, 6),
        "forearm_radius": round(0.022 * H * (r["forearm"] / (0.146 * H)) ** 0.3, 6),
        "wrist_radius": round(fr, 6),
        "palm": {"width": round(w, 6), "thickness": round(thick, 6),
                 "length": round(palm_len, 6)},
        "finger_radius": {d: round(FINGER_RADIUS[d] * Lh / 2.0, 6) for d in DIGITS},
        "distal_length": {d: round(PHALANX_FRACTIONS[d][3] * Lh, 6) for d in DIGITS},
        "skin_colour": [0.87, 0.72, 0.60],
    }
    ch = Character(name=name, offsets=offsets, limits=limits, point_joint=pj,
                   point_offset=po, body=body, description=description, source="built")
    ch.measures = {"defining": {k: round(float(v), 4) for k, v in r.items()},
                   "key": ch.key_measures()}
    return ch


#: The six bundled characters: the standard Joe and five targets differing in
#: size and proportion, like the paper's models.
BUNDLED = {
    "Joe": (Measures(stature=1.75),
            "Standard model: adult, 1.75 m, textbook proportions. The sign library is captured on Joe."),
    "Lisa": (Measures(stature=1.62, shoulder_width=0.200 * 1.62, hand=0.100 * 1.62,
                      head_height=0.137 * 1.62),
             "Adult woman, 1.62 m: narrow shoulders, small hands, relatively large head."),
    "Jali": (Measures(stature=1.92, upper_arm=0.196 * 1.92, forearm=0.158 * 1.92,
                      hand=0.116 * 1.92, shoulder_width=0.245 * 1.92),
             "Tall adult, 1.92 m: long arms (long forearms), large hands, broad shoulders."),
    "YuXin": (Measures(stature=1.22, head_height=0.175 * 1.22, upper_arm=0.170 * 1.22,
                       forearm=0.132 * 1.22, hand=0.104 * 1.22, shoulder_width=0.215 * 1.22),
              "Child, 1.22 m: large head, short arms, narrow shoulders."),
    "Susan": (Measures(stature=1.68, upper_arm=0.172 * 1.68, forearm=0.165 * 1.68,
                       hand=0.122 * 1.68, shoulder_width=0.205 * 1.68),
              "Adult, 1.68 m: short upper arms but long forearms, very large hands, narrow shoulders."),
    "Lili": (Measures(stature=1.50, head_height=0.190 * 1.50, upper_arm=0.165 * 1.50,
                      forearm=0.128 * 1.50, hand=0.095 * 1.50, shoulder_width=0.255 * 1.50),
             "Stylised cartoon figure, 1.50 m: very large head, short arms, small hands, broad shoulders."),
}


def bundled_character(name: str) -> Character:
    m, desc = BUNDLED[name]
    return build_character(name, m, desc)


def write_bundled(folder=None) -> list[Path]:
    from ..io.resources import characters_dir
    folder = Path(folder) if folder else characters_dir()
    out = []
    for name in BUNDLED:
        p = folder / f"{name}.character.json"
        c = bundled_character(name)
        c.save(p)
        out.append(p)
    return out


if __name__ == "__main__":  # pragma: no cover
    for p in write_bundled():
        print("wrote", p)
