"""Content sniffing helpers shared by the format modules."""

from __future__ import annotations

import re


def json_format(head: bytes, tag: str) -> bool:
    """Whether a JSON file's first bytes declare ``"format": tag`` (our files put it first)."""
    return re.match(rb'\s*\{\s*"format"\s*:\s*"' + re.escape(tag.encode()) + rb'"',
                    head.lstrip(b"\xef\xbb\xbf")) is not None
