"""Running batch tasks: in this process, over a process pool, or on a Dask cluster."""

from __future__ import annotations

import multiprocessing
import os
import sys
import threading
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

from ..formats import load_character as get_character
from ..model.library import load_library
from .tasks import CHUNK, plan, run_task, write_index


#: seconds to wait for a Dask scheduler before giving up (``batch --connect-timeout``)
CONNECT_TIMEOUT = 5.0


def run_batch(library, targets, out_dir, source="Joe", settings=None, workers=None,
              scheduler=None, should_stop=None, resume=True, chunk=CHUNK,
              connect_timeout=CONNECT_TIMEOUT):
    """Retarget every clip of ``library`` (a Library or folder) to each target.

    Generator: yields ``(done, total, message)`` in clips (already written clips
    count as done) and returns the list of output library folders completed.
    ``workers``: processes (default all cores; 1 runs in this process);
    ``scheduler``: a Dask scheduler address (or a ``distributed.Client``) to run
    the tasks on instead, reached within ``connect_timeout`` seconds.  ``should_stop()`` is polled as tasks finish: pending
    tasks are cancelled, finished clips stay and a re-run (``resume``) skips them.
    """
    from ..retarget import RetargetSettings
    library = library if hasattr(library, "entries") else load_library(library)
    settings = settings or RetargetSettings()
    source = get_character(source)
    targets = [get_character(t) for t in targets]
    check_inputs(library, targets, out_dir)
    tasks, total, done = plan(library, source, targets, out_dir, settings, chunk, resume)
    yield done, total, f"{done} of {total} clips already written" if done else "starting"
    stopped = False
    for n, message in _execute(tasks, workers, scheduler, should_stop, connect_timeout):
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


def check_inputs(library, targets, out_dir) -> None:
    """Everything a batch reads, checked before it writes anything (issue 27.3): every
    clip file present and a regular file, the source library's reviews (carried to the
    outputs) and those of existing output folders readable, the output folders usable."""
    from ..errors import FormatError
    from ..io.atomic import output_path
    from ..model.reviews import load_reviews
    from .tasks import output_folder
    for e in library.entries:
        p = library.clip_path(e)
        if not p.is_file():
            raise FormatError(f"the library index names {e.file!r}, which is missing", p)
    load_reviews(library.folder)
    output_path(out_dir, folder=True)
    for target in targets:
        out = output_path(output_folder(out_dir, library, target), folder=True)
        if out.exists():
            if not out.is_dir():
                raise FormatError("exists and is not a folder; not replacing it", out)
            load_reviews(out)


def _label(task):
    return f"{len(task.files)} clips -> {task.target.name}"


def worker_count(workers, n_tasks: int) -> int:
    """Processes to start: as asked (default all cores), never more than the tasks or
    the cores (issue 27.7: 32 workers for 2 tasks forked 32 processes)."""
    cores = os.cpu_count() or 1
    return max(1, min(workers or cores, cores, n_tasks))


def _execute(tasks, workers, scheduler, should_stop, connect_timeout=CONNECT_TIMEOUT):
    """Run the tasks; yields (clips finished, message), or (-1, "") once stopped."""
    if scheduler is not None:
        yield from _on_dask(tasks, scheduler, should_stop, connect_timeout)
        return
    workers = worker_count(workers, len(tasks))
    if workers <= 1 or len(tasks) <= 1:
        for t in tasks:
            if should_stop is not None and should_stop():
                yield -1, ""
                return
            run_task(t)
            yield len(t.files), _label(t)
        return
    with ProcessPoolExecutor(max_workers=workers, mp_context=pool_context(),
                             initializer=_warm_worker) as pool:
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


#: the engine's modules, imported once: before forking, or by the fork server
ENGINE_MODULES = ["core.batch.tasks", "core.retarget.pipeline", "core.retarget.stages",
                  "core.retarget.armik", "core.retarget.fingerik", "core.model.library"]


def _warm_worker():
    """Pool initializer: the engine imported once per worker, not per task."""
    import importlib
    for m in ENGINE_MODULES:
        importlib.import_module(m)


def pool_context():
    """How worker processes start, the cheapest that is safe here.

    ``fork`` (a worker starts in milliseconds with the engine already imported)
    when this process runs a single thread on Linux; with other threads running
    (a GUI, a Dask worker) forking could copy a held lock, so a ``forkserver``
    that has imported the engine once (it lives as long as this process, so later
    batches start fast too); ``spawn`` where neither exists (Windows, frozen apps).
    """
    methods = multiprocessing.get_all_start_methods()
    frozen = getattr(sys, "frozen", False)
    if sys.platform.startswith("linux") and "fork" in methods and threading.active_count() == 1 \
            and not frozen:
        _warm_worker()                  # imported here, inherited by every child
        return multiprocessing.get_context("fork")
    if "forkserver" in methods and not frozen:
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(ENGINE_MODULES)
        return ctx
    return multiprocessing.get_context("spawn")


def _on_dask(tasks, scheduler, should_stop, connect_timeout=CONNECT_TIMEOUT):
    from distributed import Client, as_completed
    from ..errors import SignRetargetError
    if isinstance(scheduler, Client):
        client = scheduler
    else:
        try:
            client = Client(scheduler, timeout=connect_timeout)
        except (OSError, TimeoutError, ValueError) as e:
            raise SignRetargetError(f"cannot reach the Dask scheduler {scheduler!r} within "
                                    f"{connect_timeout:g} s ({type(e).__name__}: "
                                    f"{str(e).splitlines()[0] if str(e) else 'no answer'})"
                                    ) from None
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
