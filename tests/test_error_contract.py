"""The error contract of issues 25 and 27: bounded reads, no hangs, messages that name
the file (and the line), strict mappings, consistency between files, outputs that are
not plain files, commands that write only when they succeed, validated options."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TINY = Path(__file__).parent / "data" / "tiny.bvh"


def _py(code: str, timeout: float = 120, **kw):
    env = dict(os.environ, PYTHONPATH=str(ROOT), OPENBLAS_NUM_THREADS="1",
               NUMBA_NUM_THREADS="1")
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                          text=True, timeout=timeout, env=env, cwd=ROOT, **kw)


# ---- a. 27.11: reading allocates in proportion to the file ---------------------------------
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="RLIMIT_AS, /proc")
def test_small_bvh_reads_under_an_address_space_limit():
    """With 512 MiB of address space left, a small BVH reads (it used to reserve 1 GiB)."""
    r = _py(f"""
        import resource, re
        from core.formats.bvh.reader import read_bvh
        from core.io import read_bytes
        vm = int(re.search(r"VmSize:\\s+(\\d+) kB", open("/proc/self/status").read()).group(1))
        limit = vm * 1024 + 512 * 1024 * 1024
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
        b = read_bvh({str(TINY)!r})
        data = read_bytes({str(TINY)!r}, "BVH file", 1024 ** 3)
        print("ok", len(b.joints), len(data))
    """)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.startswith("ok ")


def test_read_bytes_limits_and_growth(tmp_path):
    from core.errors import FormatError
    from core.io import read_bytes
    p = tmp_path / "f.bin"
    p.write_bytes(b"x" * 1000)
    assert read_bytes(p, "file", 1000) == b"x" * 1000
    with pytest.raises(FormatError, match="too large"):
        read_bytes(p, "file", 999)
    p.write_bytes(b"")
    assert read_bytes(p, "file", 10) == b""
