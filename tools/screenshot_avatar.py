"""Screenshot of an avatar target for docs/avatars.md:
``python -m tools.screenshot_avatar AVATAR [PNG] [WORD]``.

Opens the bundled library, makes ``AVATAR`` (.glb / .gltf / .vrm) the target (the route
of File > Open avatar as target), plays ``WORD`` (default CHEEK) to its closest contact,
frames the faces and grabs the window.  Needs a display:
``xvfb-run -a -s "-screen 0 1600x1000x24"``.
"""

from __future__ import annotations

import sys
import time

import app  # noqa: F401  (selects PySide6 for qtpy)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv:
        print(__doc__)
        return 2
    avatar = argv[0]
    out = argv[1] if len(argv) > 1 else "docs/avatar.png"
    word = argv[2] if len(argv) > 2 else "CHEEK"
    from tools.screenshot_editing import save_png, scripted_app, spin
    from tools.screenshot_window import show_closest_contact
    qapp = scripted_app("screenshot")
    from app.main_window import MainWindow
    from app.word_open import wait_opened
    w = MainWindow(load_bundled=True)
    w.resize(1600, 1000)
    w.show()
    spin(qapp, 0.5)
    w.target_picker.targetChosen.emit(avatar)
    t_end = time.perf_counter() + 60
    while w.target_picker.current_spec() != avatar and time.perf_counter() < t_end:
        spin(qapp, 0.05)
    w.browser.select(word)
    wait_opened(qapp, w)
    show_closest_contact(qapp, w, timeout=60)
    w.actions_by_name["markers"].setChecked(True)
    w.viewport.set_camera("face")
    spin(qapp, 0.3)
    ok = save_png(qapp, w, out)
    w.close()
    return 0 if ok else 1


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
