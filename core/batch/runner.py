"""Running batch tasks: in this process, over a process pool, or on a Dask cluster."""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

from ..model.characters import get_character
from ..model.library import load_library
from .tasks import CHUNK, plan, run_task, write_index


def run_batch(library, targets, out_dir, source="Joe", settings=None, workers=None,
              scheduler=None, should_stop=None, resume=True, chunk=CHUNK):
    """Retarget every clip of ``library`` (a Library or folder) to each target.

    Generator: yields ``(done, total, message)`` in clips (already written clips
    count as done) and returns the list of output library folders completed.
    ``workers``: processes (default all cores; 1 runs in this process);
    ``scheduler``: a Dask scheduler address (or a ``distributed.Client``) to run
    the tasks on instead.  ``should_stop()`` is polled as tasks finish: pending
    tasks are cancelled, finished clips stay and a re-run (``resume``) skips them.
    """
    from ..retarget import RetargetSettings
    library = library if hasattr(library, "entries") else load_library(library)
    settings = settings or RetargetSettings()
    source = get_character(source)
    targets = [get_character(t) for t in targets]
    tasks, total, done = plan(library, source, targets, out_dir, settings, chunk, resume)
    yield done, total, f"{done} of {total} clips already written" if done else "starting"
    stopped = False
    for n, message in _execute(tasks, workers, scheduler, should_stop):
        if n < 0:
            stopped = True
            break
        done += n
        yield done, total, message
    written = []
    if not stopped:
        for target in targets:
            folder = write_index(library, source, target, out_dir, settings)
            if folder is not None:
                written.append(folder)
        yield done, total, f"wrote {len(written)} libraries"
    return written


def _label(task):
    return f"{len(task.files)} clips -> {task.target.name}"


def _execute(tasks, workers, scheduler, should_stop):
    """Run the tasks; yields (clips finished, message), or (-1, "") once stopped."""
    if scheduler is not None:
        yield from _on_dask(tasks, scheduler, should_stop)
        return
    workers = workers or os.cpu_count() or 1
    if workers <= 1 or len(tasks) <= 1:
        for t in tasks:
            if should_stop is not None and should_stop():
                yield -1, ""
                return
            run_task(t)
            yield len(t.files), _label(t)
        return
    # spawn, not fork: the caller may be a GUI or a Dask process with threads running
    with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        pending = {pool.submit(run_task, t): t for t in tasks}
        try:
            while pending:
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for f in finished:
                    t = pending.pop(f)
                    f.result()
                    yield len(t.files), _label(t)
                if should_stop is not None and should_stop():
                    yield -1, ""
                    return
        finally:
            for f in pending:
                f.cancel()


def _on_dask(tasks, scheduler, should_stop):
    from distributed import Client, as_completed
    client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
    try:
        futures = [client.submit(run_task, t, pure=False) for t in tasks]
        label = {f.key: t for f, t in zip(futures, tasks)}
        for f in as_completed(futures):
            t = label[f.key]
            f.result()
            yield len(t.files), _label(t)
            if should_stop is not None and should_stop():
                client.cancel(futures)
                yield -1, ""
                return
    finally:
        if client is not scheduler:
            client.close()
