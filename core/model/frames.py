"""One frame numbering for everything a user reads or types: frames count from 1.

The timeline, the diagnostics, the Pose panel, the curve editor, the pin table, the
cleanup trim and the command-line options (``clean --trim``) all show and take frame
*numbers* 1..N.  Inside the program (arrays, :class:`core.model.clip.ContactPin` start and
end, the files the program writes) frames are *indices* 0..N-1; these helpers are the one
place the two meet.
"""

from __future__ import annotations

FIRST = 1        #: the number of a clip's first frame, as the user sees it


def number(index: int) -> int:
    """The frame number shown for frame ``index`` (0-based)."""
    return int(index) + FIRST


def index(number_: int) -> int:
    """The frame index (0-based) of frame number ``number_`` (1-based)."""
    return int(number_) - FIRST


def span_text(start: int, end: int) -> str:
    """Frames ``start..end`` (indices) as the user reads them: ``"15-27"``."""
    return f"{number(start)}-{number(end)}"


def parse_range(text: str, n_frames: int | None = None) -> tuple[int, int]:
    """``"A:B"`` typed by a user -- frame numbers from 1, inclusive, negative numbers
    counting from the end (-1 the last frame) -- as indices ``(start, end)``; with
    ``n_frames``, negative numbers are resolved and the range is checked.  A bad range
    raises ``ValueError`` with a one-line message."""
    try:
        a, b = (int(x) for x in text.split(":"))
    except ValueError:
        raise ValueError(f"a frame range is two frame numbers separated by ':' (from {FIRST}), "
                         f"got {text!r}") from None
    if a == 0 or b == 0:
        raise ValueError(f"frames are numbered from {FIRST} (negative from the end): got {text!r}")
    s, e = (index(a) if a > 0 else a), (index(b) if b > 0 else b)
    if n_frames is not None:
        s, e = (s + n_frames if s < 0 else s), (e + n_frames if e < 0 else e)
        if not 0 <= s <= e < n_frames:
            raise ValueError(f"frames {text} are not inside the clip's frames {FIRST}..{n_frames}")
    return s, e
