"""What the numbers mean: tooltips of the diagnostics and library, and *Help > What am I
looking at?*.

The texts follow Ge et al. (2005) and ``core.retarget``: G is the paper's
objective of the arm IK, ``G = alpha (n1 . n1') + beta (n2 . n2') + gamma (n3 . n3')``
with alpha = 0.8, beta = 0.15, gamma = 0.05 by default.
"""

from __future__ import annotations

from PySide6.QtWidgets import QMessageBox

#: tooltip of a diagnostics row, by the start of its name
DIAGNOSTIC_TIPS = {
    "Relations": "Hand-head and hand-hand relations near contact in this frame: each becomes a "
                 "constraint of the retargeting, with a weight.",
    "r-head": "Right hand near the head: the key pair is the closest right-hand point and head point.",
    "l-head": "Left hand near the head: the key pair is the closest left-hand point and head point.",
    "hands": "The two hands near each other: the key pair is the closest point of each hand.",
    "Key pair": "The two sensitive points closest to each other (the paper's key sensitive points); "
                "the retargeting keeps their distance d1 as it is on the standard character.",
    "d1": "Distance of the key pair in this frame on that pane's character (forward kinematics of the "
          "frame's pose). On the retargeted target it should equal the standard character's.",
    "Secondary pair": "The next closest pair, if it is within 3 cm (the paper's d2 <= 3): it fixes the "
                      "hand shape at the contact, solved by the finger IK.",
    "d2": "Distance of the secondary pair in this frame on that pane's character.",
    "Pair held from": "The relation fades in or out here: the temporal ramp keeps the key pair (and its "
                      "d1) of the nearest frame at full contact, so the constraint does not jump. The "
                      "distances above are this frame's own.",
    "G": "The paper's objective of the arm IK, 0 to 1 (1: the arm looks as on the standard character): "
         "G = alpha (n1.n1') + beta (n2.n2') + gamma (n3.n3'), alpha 0.8, beta 0.15, gamma 0.05.",
    "alpha term": "n1.n1': how well the hand keeps its orientation (normal of the plane through the "
                  "wrist and two hand points); 1 = the same as on the standard character.",
    "beta term": "n2.n2': how well the plane of elbow, wrist and key point keeps its direction.",
    "gamma term": "n3.n3': how well the plane of shoulder, elbow and wrist (the arm's swivel) keeps "
                  "its direction.",
    "Key-point error": "How far the retargeted key point is from where the constraint wants it, "
                       "metres shown in cm; 0 when the contact is kept exactly.",
    "Flags": "unreachable: the target's arm is too short (or too long) to put the key point where it "
             "should be; the closest reachable pose is used. limit clamped: a joint angle was held "
             "at its physiological limit.",
    "Frame": "The frame shown, counted from 1.",
    "Worst key-point error": "The largest key-point error over the clip.",
    "Mean G": "G averaged over the frames where the arm was solved.",
    "Unreachable frames": "Frames where the key point was out of the target arm's reach.",
    "Limit-clamped frames": "Frames where a joint angle was held at its limit.",
    "Frames with relations": "Frames with at least one hand-head or hand-hand relation.",
}

#: the contact classes of the library (core.model.clip.CONTACT_CLASSES)
CONTACT_TIPS = {
    "hand-head": "A hand touches the head or face (EYE, CHIN, THINK): the fingertip must land on the "
                 "same spot on every character.",
    "hand-hand": "The hands touch each other (CLAP, FRIEND): the contact must be kept.",
    "near-miss": "A hand comes close to the head or the other hand without touching: the gap must be "
                 "kept, not closed.",
    "none": "No contact: the direct copy of the joint angles is already right.",
}

LOOKING_AT = """<h3>What am I looking at?</h3>
<p>Three views of the same sign, as in Figure 9 of Ge et al. (2005):</p>
<ul>
<li><b>Standard</b> (left, blue): the recorded sign on the character it was captured on.</li>
<li><b>Direct copy</b> (middle, brown): the same joint angles on the target character &mdash; its
other arm lengths and head move the contact (a fingertip meant for the eye lands on the nose).
The label gives the distance and how far it is off the standard (<i>3.4 cm, +2.6</i>).</li>
<li><b>Retargeted</b> (right, green): the target after retargeting: the contact is back.</li>
</ul>
<p>At frames with a contact, the <span style="background:#ffd900">yellow line</span> joins the
<b>key pair</b> (the two closest sensitive points, distance <b>d1</b>) and the
<span style="background:#19ccf2">cyan line</span> the <b>secondary pair</b> (d2, within 3 cm).
<b>Diagnostics</b> shows this frame's distances on each character, and per arm <b>G</b>, the
paper's measure of how much the arm looks like the original (1 is best), with its alpha (hand
orientation), beta and gamma (arm shape) terms; <i>unreachable</i> means the target's arm cannot
reach the spot, <i>limit clamped</i> that a joint stopped at its limit. Hover over any row for
more.</p>
<p>To look closer: <b>Face</b> (5), <b>Hands</b> (6) and <b>Follow the contact</b> (F) frame
and follow the faces, the hands or the key pair in all panes; the wheel zooms toward the
cursor.</p>"""


def diagnostic_tip(name: str) -> str:
    """The tooltip of a diagnostics row named ``name`` ("" when there is none)."""
    key = name.strip()
    if key in DIAGNOSTIC_TIPS:
        return DIAGNOSTIC_TIPS[key]
    for k, tip in DIAGNOSTIC_TIPS.items():
        if key.startswith(k + " "):
            return tip
    return ""


def install_help_entry(window) -> None:
    """Add *What am I looking at?* to the window's Help menu (one entry, one function, so
    other Help modules can add theirs beside it)."""
    menu = next((a.menu() for a in window.menuBar().actions()
                 if a.menu() is not None and a.text().replace("&", "") == "Help"), None)
    if menu is None:
        menu = window.menuBar().addMenu("&Help")
    a = menu.addAction("&What am I looking at?")
    a.setObjectName("action_looking_at")
    a.triggered.connect(lambda: show_looking_at(window))
    window.actions_by_name["looking_at"] = a
    acts = [x for x in menu.actions() if x is not a]
    guide = next((k for k, x in enumerate(acts) if x.objectName() == "action_guide"), None)
    after = acts[guide + 1] if guide is not None and guide + 1 < len(acts) else (acts[0] if acts else None)
    if after is not None:
        menu.insertAction(after, a)     # just below the user guide, else first


def show_looking_at(window) -> QMessageBox:
    """Show the short guide to the window (non-modal); returns the box."""
    box = QMessageBox(QMessageBox.Information, "What am I looking at?", LOOKING_AT, QMessageBox.Ok, window)
    box.setObjectName("lookingAtBox")
    box.open()
    window._looking_at_box = box
    return box
