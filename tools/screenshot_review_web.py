"""Screenshots of an exported web study for ``docs/review.md``, taken in Debian's Chromium.

Usage (from the checkout, with the test extra's Playwright; no browser download)::

    python tools/screenshot_review_web.py WEB_DIR [OUT_DIR] [--answer REVIEWER ANSWERS.json]

``WEB_DIR`` is a folder written by ``signretarget review-study export-web``.
Writes ``review-web-phone-intro.png``, ``review-web-phone-trial.png`` (390 x 844)
and ``review-web-laptop-trial.png`` (1280 x 800) into ``OUT_DIR`` (default
``docs``), each trial shot with the video stopped mid-sign.  With ``--answer``
a *scripted* reviewer then answers every trial by keyboard (answers drawn at
random with seed 1) and the downloaded file is saved as ``ANSWERS.json``.
"""

from __future__ import annotations

import random
import sys
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
        "--disable-sync", "--no-first-run"]
PLAYING = ("() => { const v = document.getElementById('video');"
           " return v.readyState >= 2 && (v.currentTime > 0 || v.ended); }")


def _mid_sign(page) -> None:
    page.wait_for_function("() => { const v = document.getElementById('video');"
                           " return v.ended || v.currentTime > 0.45 * v.duration; }", timeout=20000)
    page.evaluate("document.getElementById('video').pause()")


def main(argv=None) -> int:
    from playwright.sync_api import sync_playwright
    argv = sys.argv[1:] if argv is None else list(argv)
    answer = None
    if "--answer" in argv:
        k = argv.index("--answer")
        answer = (argv[k + 1], Path(argv[k + 2]))
        del argv[k:k + 3]
    web, out = Path(argv[0]).resolve(), Path(argv[1] if len(argv) > 1 else "docs")
    out.mkdir(parents=True, exist_ok=True)
    text = (web / "study.js").read_text("ascii")
    import json
    data = json.loads(text.split("=", 1)[1].strip().rstrip(";"))
    first = sorted(data["reviewers"])[0]
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS, headless=True)
        phone = browser.new_context(viewport={"width": 390, "height": 844}, has_touch=True, is_mobile=True,
                                    device_scale_factor=1)
        page = phone.new_page()
        page.goto((web / "index.html").as_uri())
        page.tap("#consent")
        page.fill("#reviewer", first)
        page.screenshot(path=str(out / "review-web-phone-intro.png"), full_page=True)
        page.tap("#start")
        page.wait_for_function(PLAYING, timeout=20000)
        _mid_sign(page)
        page.screenshot(path=str(out / "review-web-phone-trial.png"))
        laptop = browser.new_context(viewport={"width": 1280, "height": 800}, accept_downloads=True)
        page = laptop.new_page()
        page.goto((web / "index.html").as_uri())
        page.click("#consent")
        page.fill("#reviewer", answer[0] if answer else first)
        page.press("#reviewer", "Enter")
        page.wait_for_function(PLAYING, timeout=20000)
        _mid_sign(page)
        page.screenshot(path=str(out / "review-web-laptop-trial.png"))
        if answer:
            rnd = random.Random(1)
            page.evaluate("document.getElementById('video').play()")
            for _ in range(len(data["reviewers"][answer[0]])):
                page.wait_for_function(PLAYING, timeout=20000)
                page.keyboard.press(rnd.choice("rrrrnu"))
            with page.expect_download() as dl:
                page.click("#download")
            dl.value.save_as(answer[1])
            print(f"{answer[1]}: the answers of {answer[0]}")
        browser.close()
    for name in ("review-web-phone-intro.png", "review-web-phone-trial.png", "review-web-laptop-trial.png"):
        print(out / name)
    return 0


if __name__ == "__main__":
    sys.exit(main())
