"""Background work of the window without a display: words read ahead (app.word_cache)
and the low priority of background threads and batch processes (app.worker_priority)."""

import multiprocessing
import os
import threading
import time

import pytest

from app.word_cache import WordCache
from app.worker_priority import BACKGROUND_NICE, lower_children, lower_this_thread


def wait_for(cond, seconds=20.0):
    t_end = time.perf_counter() + seconds
    while not cond() and time.perf_counter() < t_end:
        time.sleep(0.01)
    return cond()


def test_words_are_read_ahead_and_a_changed_file_is_read_again(small_library):
    cache = WordCache()
    try:
        cache.set_library(small_library)
        entries = small_library.entries
        assert wait_for(lambda: all(cache.get(small_library, e) is not None for e in entries))
        a, b = cache.get(small_library, entries[0]), cache.get(small_library, entries[0])
        on_disk = small_library.load(entries[0])
        assert a is not b and a.gloss == on_disk.gloss and (a.dof == on_disk.dof).all()
        a.dof[:] = 0.0                      # a copy: editing it leaves the cache alone
        assert (cache.get(small_library, entries[0]).dof == on_disk.dof).all()
        # the file changes on disk: the old read is not used any more
        path = small_library.clip_path(entries[0])
        changed = on_disk.copy(meaning="changed")
        changed.save(path)
        st = os.stat(path)
        os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + 10_000_000))
        assert cache.get(small_library, entries[0]) is None or \
            cache.get(small_library, entries[0]).meaning == "changed"
        cache.prioritise([entries[0]])
        assert wait_for(lambda: cache.get(small_library, entries[0]) is not None)
        assert cache.get(small_library, entries[0]).meaning == "changed"
        assert cache.neighbours(entries, entries[1]) == entries[2:] + entries[:1]
    finally:
        cache.stop()


def test_another_library_is_not_served_from_the_cache(small_library, tmp_path):
    cache = WordCache()
    try:
        cache.set_library(small_library)
        assert wait_for(lambda: cache.get(small_library, small_library.entries[0]) is not None)
        cache.set_library(None)
        assert cache.get(small_library, small_library.entries[0]) is None
    finally:
        cache.stop()


@pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="per-thread priorities are Linux's")
def test_background_thread_runs_at_low_priority_and_the_caller_does_not():
    main_nice = os.getpriority(os.PRIO_PROCESS, threading.get_native_id())
    seen = []

    def work():
        lower_this_thread()
        seen.append(os.getpriority(os.PRIO_PROCESS, threading.get_native_id()))
    t = threading.Thread(target=work)
    t.start()
    t.join()
    assert seen == [max(BACKGROUND_NICE, main_nice)]
    assert os.getpriority(os.PRIO_PROCESS, threading.get_native_id()) == main_nice


def _sleep(seconds):
    time.sleep(seconds)


@pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="per-thread priorities are Linux's")
def test_batch_worker_processes_are_lowered():
    ctx = multiprocessing.get_context("spawn")
    p = ctx.Process(target=_sleep, args=(5.0,))
    p.start()
    try:
        done = set()
        lower_children(done)
        assert p.pid in done
        tids = [int(t) for t in os.listdir(f"/proc/{p.pid}/task")]
        assert all(os.getpriority(os.PRIO_PROCESS, t) >= BACKGROUND_NICE for t in tids)
    finally:
        p.terminate()
        p.join()
