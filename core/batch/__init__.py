"""Whole-library batches: every clip of a library retargeted to several targets,
over all cores (a process pool) or a Dask cluster, resumable.

::

    from core.batch import run_batch
    for done, total, message in run_batch("resources/library", ["Lisa", "Lili"], "out"):
        print(done, total, message)

Output: one library folder per target, ``OUT/<library>-<target>/``, each clip
written (atomically) as soon as it is retargeted and the library index once
all its clips are there; a re-run skips the clips already written.
"""

from .runner import run_batch
from .tasks import Task, output_folder, plan, run_task

__all__ = ["Task", "output_folder", "plan", "run_batch", "run_task"]
