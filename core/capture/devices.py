"""Device names of the command line and the GUI: ``cyberglove:PORT``, ``5dt:PORT``, ``fastrak:PORT``, ``flock:PORT``."""

from __future__ import annotations

from .cyberglove import CyberGlove
from .dt5 import DataGlove5
from .fastrak import Fastrak
from .flock import Flock
from .ports import DeviceError

DRIVERS = {"cyberglove": CyberGlove, "5dt": DataGlove5, "fastrak": Fastrak, "flock": Flock}
GLOVES = ("cyberglove", "5dt")
TRACKERS = ("fastrak", "flock")


def parse_spec(spec: str, kind: str) -> tuple[str, str]:
    """``"fastrak:/dev/pts/3"`` -> ``("fastrak", "/dev/pts/3")``; the port may hold colons (URLs)."""
    allowed = GLOVES if kind == "glove" else TRACKERS
    name, sep, port = spec.partition(":")
    name = name.strip().lower()
    if not sep or not port:
        raise DeviceError(f"expected {kind} as DEVICE:PORT (DEVICE one of {', '.join(allowed)}), got {spec!r}")
    if name not in allowed:
        raise DeviceError(f"unknown {kind} {name!r} (one of {', '.join(allowed)})")
    return name, port


def make_driver(name: str, port: str, **options):
    """A driver by device name; ``options`` go to its constructor (unset ones dropped)."""
    return DRIVERS[name](port, **{k: v for k, v in options.items() if v is not None})


def make_emulator(name: str, **options):
    """An emulator by device name (imported lazily: drivers need no emulator code)."""
    if name == "cyberglove":
        from .emu_cyberglove import CyberGloveEmulator as E
    elif name == "5dt":
        from .emu_dt5 import DataGlove5Emulator as E
    elif name == "fastrak":
        from .emu_fastrak import FastrakEmulator as E
    elif name == "flock":
        from .emu_flock import FlockEmulator as E
    else:
        raise DeviceError(f"no emulator for {name!r} (one of {', '.join(DRIVERS)})")
    return E(**{k: v for k, v in options.items() if v is not None})
