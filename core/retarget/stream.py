"""Frame-at-a-time retargeting for live capture: the single-frame path.

:class:`StreamRetargeter` runs the stages of :data:`.sequence.STAGES` on one frame at a
time (all but the temporal ones, which need neighbouring frames), with what a stream needs and nothing a clip needs:

* no clips -- no :class:`~core.model.clip.Clip`, no direct-copy clip, no
  provenance; the frame goes in as an array (70,) and comes out as one;
* no per-frame diagnostics objects -- the relation dicts, key errors and
  key-vector errors of :func:`.stages.diagnostics` are computed only when
  :meth:`StreamRetargeter.frame_info` asks for them (the last frame's);
* buffers reused -- the input row, its sequence id and the context (chains,
  chests) live as long as the stream;
* temporal coherence -- the last solved elbow and hand rotation of each arm
  are carried from frame to frame (a hard frame warm-starts from the previous
  one), as :func:`.pipeline.retarget_steps` does with its ``state``;
* compiled forward kinematics (:mod:`.kernel_fk`) for every stage, beside the
  compiled analysis, contacts and body depths the clip path shares.

A frame is retargeted as :func:`.pipeline.retarget_steps` retargets a one-frame
clip with the same state, within 1e-9 (the compiled kinematics rounds
differently from numpy's; bit for bit with the numpy reference selected;
tested), so the temporal ramp, which needs the coming frames, is not applied.
A frame with NaN or infinite angles is replaced by the last valid frame of the
stream (the rest pose before any).  Angles in radians.
"""

from __future__ import annotations

import numpy as np

from ..model.characters import get_character
from ..model.kinematics import forward
from ..model.skeleton import N_DOF
from . import kernel_fk, stages
from .result import RetargetResult, RetargetSettings
from .sequence import REPORT, STAGES, TEMPORAL, check, run
from .arms import Context


class StreamRetargeter:
    """Retargets a stream of frames from ``source`` to ``target``, keeping the elbow coherent.

    ``settings`` default to :class:`.RetargetSettings` with ``g_good = 0.95`` (the
    live preview accepts a slightly lower G for latency); ``fps`` is the stream's
    frame rate.  ``reference``: the same streaming path on the clip path's numpy
    forward kinematics instead of the compiled one (:mod:`.kernel_fk`); the compiled
    relation pairs, contact rows and body depths are shared by both.  Kept as the
    benchmark's peer and the tests' reference for the kinematics.  ``sequence``: the
    stages (default :data:`.sequence.STAGES`); a frame runs all but the ``TEMPORAL``
    ones, the ``REPORT`` ones when :meth:`frame_info` asks.
    """

    def __init__(self, source, target, settings: RetargetSettings | None = None, fps=100.0,
                 reference=False, sequence=None):
        self.source = get_character(source)
        self.target = get_character(target)
        self.settings = settings or RetargetSettings(g_good=0.95)
        self.fps = float(fps)
        self.sequence = STAGES if sequence is None else check(sequence)
        self.context = Context(self.source, self.target, self.settings,
                               fk=forward if reference else kernel_fk.forward)
        self.state = {}
        self._q = np.zeros((1, N_DOF))       # the frame being retargeted (last valid one kept)
        self._seg = np.zeros(1, np.int64)
        self._job = None
        self.invalid = False                 # whether the last frame was replaced (NaN / inf)

    def reset(self):
        """Forget the stream's past (the next frame starts a new sequence)."""
        self.state = {}
        self._q[:] = 0.0
        self._job = None

    def step(self, q) -> np.ndarray:
        """Retarget one frame ``q`` (70,) radians; returns the target's angles (70,)."""
        q = np.asarray(q, dtype=np.float64).reshape(N_DOF)
        self.invalid = not np.isfinite(q).all()
        if not self.invalid:
            self._q[0] = q
        if self.settings.method == "direct":
            self._job = None
            return self._q[0].copy()
        job = stages.Job(ctx=self.context, q_src=self._q.copy(), seg=self._seg, fps=self.fps,
                         clip_pins=[], state=self.state)
        for stage in self.sequence:
            if stage.kind not in (TEMPORAL, REPORT):    # one frame: no neighbours; diagnostics on demand
                for _ in run(stage, job):
                    pass
        self._job = job
        return job.q_out[0]

    def frame_info(self) -> dict:
        """Diagnostics of the last frame, as :meth:`.RetargetResult.frame_info` gives
        them for a clip (relations, G and its terms, key error, flags); {} before any
        frame or with ``method='direct'``."""
        job = self._job
        if job is None:
            return {}
        if job.diag.get("relations") is None:
            job.state = None                 # the stream state was already carried on
            for stage in self.sequence:
                if stage.kind == REPORT:
                    for _ in run(stage, job):
                        pass
            job.diag["invalid_input"] = np.array([self.invalid])
        return RetargetResult(clip=None, direct=None, diagnostics=job.diag).frame_info(0)


__all__ = ["StreamRetargeter"]
