"""The glTF / VRM format's registry entry: avatars as characters (``.glb``, ``.gltf``,
``.vrm``) and motion written on an avatar (``.glb``: the avatar with the word's animation;
``.vrma``: VRM Animation for a VRM avatar).

A character read from ``AVATAR.glb`` is saved beside it as ``AVATAR.character.json`` (the
sensitive-point editor corrects that file); while that file is newer than the avatar it is
what is read.  The reader (:mod:`.reader`, pygltflib) is imported only when a file is read.
"""

from __future__ import annotations

from pathlib import Path

from ...errors import FormatError
from ..registry import Format

READ = (".glb", ".vrm", ".gltf")
WRITE = (".glb", ".vrma")


def _sniff(head: bytes) -> bool:
    return head[:4] == b"glTF"


def beside(path) -> Path:
    """``AVATAR.character.json`` next to ``AVATAR.glb``."""
    p = Path(path)
    return p.with_name(p.name.split(".")[0] + ".character.json")


def _load_character(path, units=None):
    from ...model.characters import load_file
    from .convert import character_from_avatar
    p = Path(path)
    if p.name.lower().endswith(".vrma"):
        raise FormatError("a .vrma file is an animation, not an avatar", p)
    side = beside(p)
    try:
        if side.is_file() and p.is_file() and side.stat().st_mtime >= p.stat().st_mtime:
            ch = load_file(side)
            ch.source = str(p)        # the avatar it was built from (motion is written on it)
            return ch
    except OSError:
        pass
    ch = character_from_avatar(p)
    try:
        ch.save(side)
    except OSError:
        pass                      # a read-only folder: the character is still built
    # as the file holds it (rounded), so the first use and every later one retarget alike
    return type(ch).from_dict(ch.to_dict(), p)


def _avatar_of(rig, character):
    for cand in (rig, getattr(character, "source", None)):
        if cand and str(cand).lower().endswith(READ) and Path(cand).is_file():
            return cand
    return None


def _save(path, clip, character, rig=None, units=None, header=True) -> list:
    name = Path(path).name.lower()
    avatar = _avatar_of(rig, character)
    if name.endswith(".vrma"):
        from .export import write_vrma
        return write_vrma(path, clip, character, avatar)
    if name.endswith(".glb"):
        from .export import write_glb
        return write_glb(path, clip, character, avatar)
    raise FormatError(f"motion on an avatar is written as {' or '.join(WRITE)}", path)


FORMAT = Format(name="gltf", label="glTF 2.0 / VRM avatars and animation",
                suffixes=(".glb", ".vrm", ".gltf", ".vrma"), sniff=_sniff,
                load_character=_load_character, save_motion=_save)
