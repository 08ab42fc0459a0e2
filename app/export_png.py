"""PNG export of the viewport: a word-target-frame file name and an optional caption.

The caption is a strip under the image with the word, the characters, the
frame and the distances of the frame's key pair on each pane, e.g.
``EYE (eye) | Joe -> Lisa | frame 37/52 (1.20 s) | r-head: Joe 0.0 cm,
Lisa direct copy 2.3 cm, Lisa retargeted 0.0 cm``.  Files are written
atomically (``core.io.atomic``).
"""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import QBuffer, QIODevice, QRect, Qt
from PySide6.QtGui import QColor, QFont, QImage, QPainter

from core.io.atomic import write_bytes_atomic
from core.model.library import slug

CAPTION_PT = 11
CAPTION_PAD = 8   # pixels around the caption text


def default_name(gloss: str, target: str, frame: int) -> str:
    """``word-target-frame.png`` (frame 1-based, three digits), e.g. ``eye-lisa-037.png``."""
    return f"{slug(gloss or 'clip')}-{slug(target or 'target')}-{frame + 1:03d}.png"


def caption_text(gloss, meaning, source, target, frame, n_frames, fps, relations, names) -> str:
    """One-line caption: word, characters, frame and the key-pair distances on each pane.

    ``relations``: :attr:`DiagnosticsPanel.frame_relations` of the frame; ``names``:
    role -> pane name.
    """
    word = f"{gloss} ({meaning})" if meaning else (gloss or "clip")
    parts = [word, f"{source} -> {target}", f"frame {frame + 1}/{n_frames} ({frame / (fps or 30.0):.2f} s)"]
    for r in relations:
        dist = ", ".join(f"{names.get(role, role)} {100 * d:.1f} cm" for role, d in r["distances"]["key"].items())
        parts.append(f"{r['relation']}: {dist}" if dist else r["relation"])
    return " | ".join(parts)


def save_png(image: np.ndarray, path, caption: str = "") -> None:
    """Save an RGB image (H, W, 3) uint8 as PNG at ``path``, with ``caption`` under it."""
    img = np.ascontiguousarray(image[..., :3], dtype=np.uint8)
    h, w = img.shape[:2]
    qimg = QImage(img.data, w, h, 3 * w, QImage.Format_RGB888).copy()
    if caption:
        qimg = _with_caption(qimg, caption)
    buf = QBuffer()
    buf.open(QIODevice.WriteOnly)
    if not qimg.save(buf, "PNG"):
        raise OSError(f"cannot encode {path} as PNG")
    write_bytes_atomic(path, bytes(buf.data()))


def _with_caption(qimg: QImage, caption: str) -> QImage:
    font = QFont()
    font.setPointSize(CAPTION_PT)
    probe = QPainter(qimg)
    probe.setFont(font)
    flags = Qt.TextWordWrap | Qt.AlignLeft | Qt.AlignVCenter
    box = probe.boundingRect(QRect(0, 0, qimg.width() - 2 * CAPTION_PAD, 10000), flags, caption)
    probe.end()
    strip = box.height() + 2 * CAPTION_PAD
    out = QImage(qimg.width(), qimg.height() + strip, QImage.Format_RGB888)
    out.fill(QColor(255, 255, 255))
    p = QPainter(out)
    p.drawImage(0, 0, qimg)
    p.setFont(font)
    p.setPen(QColor(20, 20, 30))
    p.drawText(QRect(CAPTION_PAD, qimg.height() + CAPTION_PAD, qimg.width() - 2 * CAPTION_PAD, box.height()),
               flags, caption)
    p.end()
    return out
