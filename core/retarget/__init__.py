"""Retargeting (Ge et al. 2005): sensitive-point analysis, mapping, arm IK, finger IK.

Public API::

    direct(clip, target) -> Clip                      # joint angles copied ("before")
    retarget(clip, source, target, settings) -> RetargetResult
    retarget_steps(clip, source, target, settings)    # generator: yields (done, total),
                                                      # returns RetargetResult (StopIteration.value)
    retarget_batch(clips, source, target, settings) -> [RetargetResult]   # vectorised in blocks
    retarget_batch_iter(clips, source, target, settings)  # the same, yielded clip by clip
                                                          # (bounded memory, any library size)
"""

from .api import (RetargetResult, RetargetSettings, direct, retarget, retarget_batch,
                  retarget_batch_iter, retarget_batch_steps, retarget_steps)

__all__ = ["RetargetResult", "RetargetSettings", "direct", "retarget", "retarget_batch",
           "retarget_batch_iter", "retarget_batch_steps", "retarget_steps"]
