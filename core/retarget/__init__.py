"""Retargeting (Ge et al. 2005): sensitive-point analysis, mapping, arm IK, finger IK.

Public API::

    direct(clip, target) -> Clip                      # joint angles copied ("before")
    retarget(clip, source, target, settings) -> RetargetResult
    retarget_steps(clip, source, target, settings)    # generator: yields (done, total),
                                                      # returns RetargetResult (StopIteration.value)
    retarget_batch(clips, source, target, settings) -> [RetargetResult]   # vectorised in blocks
    retarget_batch_iter(clips, source, target, settings)  # the same, yielded clip by clip
                                                          # (bounded memory, any library size)
    StreamRetargeter(source, target).step(q) -> q_out  # one frame at a time (live capture)

The arm IK's candidate evaluation is compiled (:mod:`.kernel`, numba); the
numpy reference is selected with ``SIGNRETARGET_KERNEL=numpy``.
"""

from .api import (RetargetResult, RetargetSettings, direct, retarget, retarget_batch,
                  retarget_batch_iter, retarget_batch_steps, retarget_steps)
from .stream import StreamRetargeter

__all__ = ["RetargetResult", "RetargetSettings", "StreamRetargeter", "direct", "retarget", "retarget_batch",
           "retarget_batch_iter", "retarget_batch_steps", "retarget_steps"]
