"""Background work that yields the CPU to the GUI thread (Qt-free).

On Linux every thread has its own nice value: :func:`lower_this_thread` raises the
calling thread's to :data:`BACKGROUND_NICE`, so while a retargeting or the
read-ahead of words runs the scheduler gives the GUI thread (and the OpenGL
rasteriser threads it starts) the cores first, and the background work the rest.
:func:`lower_children` does the same for the worker processes of a batch.  (The
batch's own thread in the window's process stays at normal priority: it holds
Python's GIL now and then, and a low-priority holder of the GIL that the scheduler
leaves waiting would stall the GUI thread behind it.)  Elsewhere these do nothing.
"""

from __future__ import annotations

import functools
import multiprocessing
import os
import threading

BACKGROUND_NICE = 10   # 0 is normal, 19 the lowest priority


def lower_this_thread(nice: int = BACKGROUND_NICE) -> None:
    """Lower the calling thread's CPU priority to ``nice`` (where threads have their own)."""
    if hasattr(os, "setpriority") and hasattr(threading, "get_native_id"):
        _lower(threading.get_native_id(), nice)


def _lower(tid: int, nice: int) -> None:
    try:
        if os.getpriority(os.PRIO_PROCESS, tid) < nice:
            os.setpriority(os.PRIO_PROCESS, tid, nice)
    except OSError:
        pass


def lower_children(done: set, nice: int = BACKGROUND_NICE) -> None:
    """Lower the priority of every thread of this process's child processes not in
    ``done`` (their pids), and add them to ``done`` (Linux; elsewhere nothing)."""
    if not os.path.isdir("/proc/self/task"):
        return
    for child in multiprocessing.active_children():
        if child.pid is None or child.pid in done:
            continue
        try:
            tids = [int(t) for t in os.listdir(f"/proc/{child.pid}/task")]
        except OSError:
            continue
        for tid in tids:
            _lower(tid, nice)
        done.add(child.pid)


def children_in_background(gen_fn):
    """Wrap a generator function that starts worker processes (a batch) so that, at each
    step it yields, the processes it has started run at low priority."""
    @functools.wraps(gen_fn)
    def run(*args, **kwargs):
        done: set = set()
        gen = gen_fn(*args, **kwargs)
        while True:
            try:
                item = next(gen)
            except StopIteration as stop:
                return stop.value
            lower_children(done)
            yield item
    return run


def in_background(gen_fn):
    """Wrap a generator function so that it lowers its thread's priority when it starts
    (for superqt's ``create_worker``, which runs the generator in a worker thread)."""
    @functools.wraps(gen_fn)
    def run(*args, **kwargs):
        lower_this_thread()
        return (yield from gen_fn(*args, **kwargs))
    return run
