"""Demo mode: a CyberGlove and a FASTRAK emulator on ptys, one performance clock.

Lets anyone try capture without hardware: the panel connects to them like to
real devices.  The motion starts with a second at rest (for the tracker
alignment), then plays a clip (looped) or the synthetic motion.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from core.capture.emu_cyberglove import CyberGloveEmulator
from core.capture.emu_fastrak import FastrakEmulator
from core.capture.motion import ClipMotion, SyntheticMotion

REST_LEAD_S = 1.0


class DemoDevices:
    """Start and stop the two emulators; ``glove_port`` and ``tracker_port`` to connect to."""

    def __init__(self, clip=None, side: str = "r"):
        self._dir = tempfile.TemporaryDirectory(prefix="signretarget-demo-")
        d = Path(self._dir.name)
        motion = ClipMotion(clip, lead=REST_LEAD_S) if clip is not None else SyntheticMotion(lead=REST_LEAD_S)
        epoch = time.monotonic()
        self.glove = CyberGloveEmulator(motion=motion, side=side, epoch=epoch, link=str(d / "cyberglove"))
        self.tracker = FastrakEmulator(motion=motion, side=side, epoch=epoch, link=str(d / "fastrak"))
        self.glove.start()
        self.tracker.start()

    @property
    def glove_port(self) -> str:
        return self.glove.port

    @property
    def tracker_port(self) -> str:
        return self.tracker.port

    def restart_motion(self) -> None:
        """Begin the performance again (rest first), e.g. before aligning."""
        epoch = time.monotonic()
        self.glove.epoch = self.tracker.epoch = epoch

    def stop(self) -> None:
        self.glove.stop()
        self.tracker.stop()
        self._dir.cleanup()
