"""Menus, toolbar and keyboard shortcuts of the main window.

Every action is created here and stored in ``window.actions_by_name`` so tests
and docs refer to actions by name; each is connected to a method of the window,
its timeline or its viewport.
"""

from __future__ import annotations

from functools import partial

from PySide6.QtCore import Qt
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QLabel, QStyle

#: name -> (menu, text, shortcut, slot (a function of the window, or None), checkable)
ACTIONS = [
    ("open", "&File", "&Open clip or BVH...", QKeySequence.Open, lambda w: w.files.open_file_dialog, False),
    ("open_library", "&File", "Open &library...", "Ctrl+L", lambda w: w.files.open_library_dialog, False),
    ("open_avatar", "&File", "Open &avatar as target...", None, lambda w: w.target_picker.choose_avatar,
     False),
    ("recent", "&File", None, None, None, False),
    ("export_png", "&File", "&Export viewport as PNG...", "Ctrl+E", lambda w: w.files.export_png_dialog, False),
    ("png_caption", "&File", "&Caption on exported images", None, None, True),
    ("batch", "&File", "&Batch retarget library...", "Ctrl+B", lambda w: w.files.open_batch_dialog, False),
    ("quit", "&File", "&Quit", QKeySequence.Quit, lambda w: w.close, False),
    ("play", "&Playback", "&Play / pause", "Space", lambda w: w.timeline.toggle, False),
    ("next", "&Playback", "&Next frame", "Right", lambda w: partial(w.timeline.step, 1), False),
    ("prev", "&Playback", "P&revious frame", "Left", lambda w: partial(w.timeline.step, -1), False),
    ("first", "&Playback", "&First frame", "Home", lambda w: w.timeline.first, False),
    ("last", "&Playback", "&Last frame", "End", lambda w: w.timeline.last, False),
    ("faster", "&Playback", "&Faster", "]", lambda w: partial(w.timeline.change_speed, 1), False),
    ("slower", "&Playback", "&Slower", "[", lambda w: partial(w.timeline.change_speed, -1), False),
    ("loop", "&Playback", "L&oop", "L", lambda w: w.timeline.loop_box.setChecked, True),
    ("cam_front", "&View", "&Front view", "1", lambda w: partial(w.viewport.set_camera, "front"), False),
    ("cam_side", "&View", "&Side view", "2", lambda w: partial(w.viewport.set_camera, "side"), False),
    ("cam_signer", "&View", "Si&gner's view", "3", lambda w: partial(w.viewport.set_camera, "signer"), False),
    ("cam_quarter", "&View", "&Three-quarter view", "4",
     lambda w: partial(w.viewport.set_camera, "three_quarter"), False),
    ("cam_face", "&View", "F&ace view (follows the faces)", "5", lambda w: partial(w.viewport.set_follow, "face"),
     False),
    ("cam_hands", "&View", "&Hands view (follows the hands)", "6",
     lambda w: partial(w.viewport.set_follow, "hands"), False),
    ("follow_contact", "&View", "Follow the &contact", "F",
     lambda w: (lambda on: w.viewport.set_follow("contact" if on else None)), True),
    ("cam_reset", "&View", "&Reset camera", "R", lambda w: w.viewport.reset_camera, False),
    ("two_panes", "&View", "&Two panes (hide direct copy)", "T", lambda w: w.viewport.set_two_panes, True),
    ("markers", "&View", "Sensitive-point &markers", "M", lambda w: w.viewport.set_markers_visible, True),
    ("root_motion", "&View", "R&oot motion", "W", lambda w: w.viewport.set_root_motion, True),
    ("retarget", "&Retarget", "&Retarget current clip", "F5", lambda w: w.retargeting.start_retarget, False),
    ("cancel", "&Retarget", "&Cancel retargeting", "Escape", lambda w: w.retargeting.cancel_retarget, False),
    ("shortcuts", "&Help", "&Keyboard shortcuts", "F1", lambda w: w.show_shortcuts, False),
    ("about", "&Help", "&About SignRetarget", None, lambda w: w.show_about, False),
]

TOOLBAR = ["open", "open_library", None, "TARGET", "retarget", "cancel", None, "play", None,
           "cam_front", "cam_side", "cam_signer", "cam_quarter", "cam_face", "cam_hands", "follow_contact",
           "cam_reset", "two_panes", "markers", None,
           "export_png", "batch"]

ICONS = {"open": QStyle.SP_DialogOpenButton, "open_library": QStyle.SP_DirOpenIcon,
         "export_png": QStyle.SP_DialogSaveButton, "play": QStyle.SP_MediaPlay,
         "next": QStyle.SP_MediaSeekForward, "prev": QStyle.SP_MediaSeekBackward,
         "first": QStyle.SP_MediaSkipBackward, "last": QStyle.SP_MediaSkipForward,
         "retarget": QStyle.SP_BrowserReload, "cancel": QStyle.SP_BrowserStop,
         "about": QStyle.SP_MessageBoxInformation, "batch": QStyle.SP_FileDialogDetailedView,
         "quit": QStyle.SP_DialogCloseButton}

#: tooltips that say what an action is for (the label alone when missing)
TIPS = {
    "open": "Open a clip (.sgclip) or a BVH file; a BVH plays on its own skeleton",
    "open_library": "Open a sign library folder (library.json and its clips)",
    "open_avatar": "Retarget onto your own avatar (.glb, .gltf or .vrm), drawn skinned in the panes",
    "export_png": "Save the viewport as word-target-frame.png, with a caption if File > Caption is on",
    "batch": "Retarget every word of the library to chosen targets and write one library per target",
    "retarget": "Retarget the clip onto the target again (the direct copy shows at once)",
    "cancel": "Stop the retargeting running in the background",
    "play": "Play or pause at the clip's frame rate (frames are dropped, not slowed, on a slow display)",
    "cam_signer": "From the front at head height: the view of someone watching the signer",
    "cam_face": "Frame the faces in every pane and follow them",
    "cam_hands": "Frame the signing hands in every pane and follow them",
    "follow_contact": "Frame the active key pair (the yellow line) in every pane and follow it; "
                      "the hands when no contact is near",
    "two_panes": "Hide the direct copy to compare the standard and the retargeted character",
    "markers": "Show the 55 sensitive points (head, hands) the contacts are measured between",
    "root_motion": "Show the clip's root motion (the character walks and turns, the camera follows); "
                   "off pins the pelvis in place. Only clips with root motion (imported BVH) move",
    "png_caption": "Add a caption to exported images: word, characters, frame and distances",
}

TOOL_TEXT = {"cam_face": "Face", "cam_hands": "Hands", "follow_contact": "Follow contact",
             "cam_front": "Front", "cam_side": "Side", "cam_signer": "Signer", "cam_quarter": "3/4",
             "cam_reset": "Reset", "two_panes": "2 panes", "markers": "Markers",
             "open_library": "Library", "export_png": "PNG", "batch": "Batch",
             "open": "Open", "retarget": "Retarget", "cancel": "Cancel", "play": "Play"}


def build(window) -> dict[str, QAction]:
    """Create menus, toolbar and shortcuts on ``window``; returns actions by name."""
    menus, acts = {}, {}
    style = window.style()
    for name, menu, text, key, handler, checkable in ACTIONS:
        m = menus.get(menu) or window.menuBar().addMenu(menu)
        menus[menu] = m
        if name == "recent":
            window.recent_menu = m.addMenu("Open &recent")
            window.recent_menu.aboutToShow.connect(window.files.fill_recent_menu)
            continue
        a = QAction(text, window)
        a.setObjectName(f"action_{name}")
        if key is not None:
            a.setShortcut(QKeySequence(key))
            a.setShortcutContext(Qt.WindowShortcut)
        if name in ICONS:
            a.setIcon(style.standardIcon(ICONS[name]))
        a.setCheckable(checkable)
        a.setIconText(TOOL_TEXT.get(name, text.replace("&", "")))
        tip = TIPS.get(name, text.replace("&", ""))
        a.setToolTip(f"{tip} ({a.shortcut().toString()})" if key else tip)
        if handler is not None:  # else a setting the window reads when needed
            slot = handler(window)
            (a.toggled if checkable else a.triggered).connect(slot if checkable else (lambda _=False, s=slot: s()))
        m.addAction(a)
        window.addAction(a)
        acts[name] = a
    tb = window.addToolBar("Main")
    tb.setObjectName("mainToolbar")
    tb.setToolButtonStyle(Qt.ToolButtonTextBesideIcon)
    for name in TOOLBAR:
        if name is None:
            tb.addSeparator()
        elif name == "TARGET":
            tb.addWidget(QLabel(" Target: ", tb))
            tb.addWidget(window.target_picker)
        else:
            tb.addAction(acts[name])
    window.toolbar = tb
    return acts
