"""Atomic saves: temporary file (or folder) beside the target, fsync, rename.

Temporary names are recognisable -- ``.<name>.sr-tmp-<pid>-<random>`` (and
``.<name>.sr-old-<pid>-<random>`` for a folder being replaced) -- so that what a
killed process leaves behind is found and removed by the next save (or library
open) of the same target: :func:`clean_leftovers` removes such entries whose
process is gone, or that belong to this process id but are older than this
process.  Nothing else is ever deleted: a user's own ``.<name>.old`` stays.

Folders are replaced with :func:`replace_folder`: the new folder is built
beside the old one and the two are exchanged in one atomic step
(``renameat2(RENAME_EXCHANGE)``, Linux 3.15+ on ext4, xfs, btrfs, tmpfs), so a
complete folder is at the path at every instant; the old one is then removed.
"""

from __future__ import annotations

import ctypes
import errno
import json
import os
import re
import shutil
import tempfile
import time
from pathlib import Path

from ..errors import SignRetargetError

TMP_TAG, OLD_TAG = "sr-tmp", "sr-old"
_STARTED = time.time()   # this process's start, as far as the project can tell
_LEFTOVER = re.compile(r"^\.(?P<name>.+)\.sr-(?:tmp|old)-(?P<pid>\d+)-[A-Za-z0-9_]+$")


def temp_prefix(path, tag: str = TMP_TAG) -> str:
    """The name prefix of this process's temporary siblings of ``path``."""
    return f".{Path(path).name}.{tag}-{os.getpid()}-"


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return pid <= 2 ** 22   # exists (another user's) if it is a real pid
    return True


def is_leftover(entry: Path, name: str) -> bool:
    """True when ``entry`` is a temporary sibling of ``name`` left by a dead save."""
    m = _LEFTOVER.match(entry.name)
    if not m or m.group("name") != name:
        return False
    pid = int(m.group("pid"))
    if not _alive(pid):
        return True
    try:
        return pid == os.getpid() and entry.lstat().st_mtime < _STARTED
    except OSError:
        return False


def clean_leftovers(path) -> int:
    """Remove the temporary siblings of ``path`` left by killed saves; returns how many."""
    path = Path(path)
    n = 0
    try:
        entries = list(path.parent.iterdir())
    except OSError:
        return 0
    for e in entries:
        if is_leftover(e, path.name):
            try:
                if e.is_dir() and not e.is_symlink():
                    shutil.rmtree(e)
                else:
                    e.unlink()
                n += 1
            except OSError:
                pass   # read-only folder, a race with another cleaner: leave it
    return n


def _fsync_dir(folder) -> None:
    try:  # make the rename durable
        dfd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    except OSError:
        pass


class WriteError(SignRetargetError, OSError):
    """A write that did not complete -- a short write, a full disk, a file over the size
    limit (``EFBIG``), a failed fsync -- naming the file.

    Both a :class:`core.errors.SignRetargetError` (the command line exits 2 with
    ``str(err)``, one line) and an :class:`OSError` (``errno``, ``strerror``,
    ``filename`` set; code that catches OSError around a save keeps working).
    """

    def __init__(self, path, err: OSError | None = None, what: str = "file"):
        code = (err.errno if err is not None else None) or errno.EIO
        why = (err.strerror if err is not None else None) or (str(err) if err is not None else "") \
            or "short write: not every byte reached the file (is the disk full?)"
        OSError.__init__(self, code, why, str(path))
        self.what = what

    def __str__(self) -> str:
        text = f"{self.filename}: could not write the {self.what}: {self.strerror}"
        return text.replace("\n", " ").encode("utf-8", "backslashreplace").decode("utf-8")


def write_all(fd: int, data: bytes, path, what: str = "file") -> None:
    """Write every byte of ``data`` to the open file ``fd``, looping over short writes;
    a write that makes no progress or fails raises :class:`WriteError` naming ``path``."""
    view = memoryview(data)
    while view:
        try:
            n = os.write(fd, view)
        except InterruptedError:
            continue
        except OSError as e:
            raise WriteError(path, e, what) from None
        if n <= 0:
            raise WriteError(path, None, what)
        view = view[n:]


def write_bytes_atomic(path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see the old or the new file, never half.

    A failure at any point leaves the previous file untouched; leftovers of
    earlier killed saves of the same file are removed first.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    clean_leftovers(path)
    fd, tmp = tempfile.mkstemp(prefix=temp_prefix(path), suffix="", dir=path.parent)
    try:
        # mkstemp makes the file private; give it the mode a plain open() would
        try:
            mode = os.stat(path).st_mode & 0o777
        except FileNotFoundError:
            umask = os.umask(0)
            os.umask(umask)
            mode = 0o666 & ~umask
        os.chmod(tmp, mode)
        with os.fdopen(fd, "wb", buffering=0) as f:
            try:
                write_all(f.fileno(), data, path)
                os.fsync(f.fileno())
            except OSError as e:   # a full disk, EFBIG: name the file (WriteError is an OSError)
                raise e if isinstance(e, WriteError) else WriteError(path, e) from None
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    _fsync_dir(path.parent)


def write_text_atomic(path, text: str) -> None:
    write_bytes_atomic(path, text.encode("utf-8"))


def write_json_atomic(path, obj, indent=1) -> None:
    text = json.dumps(obj, indent=indent, ensure_ascii=False, allow_nan=False)
    write_text_atomic(path, text + "\n")


def make_temp_folder(path) -> Path:
    """A new empty temporary sibling folder of ``path`` (recognisable, see the module doc)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    clean_leftovers(path)
    return Path(tempfile.mkdtemp(prefix=temp_prefix(path), dir=path.parent))


_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def exchange(a, b) -> None:
    """Swap the two existing paths ``a`` and ``b`` in one atomic step.

    Raises OSError (``ENOSYS``/``EINVAL``) where the OS or file system cannot.
    """
    try:
        fn = ctypes.CDLL(None, use_errno=True).renameat2
    except (AttributeError, OSError):
        raise OSError(errno.ENOSYS, "renameat2 is not available") from None
    r = fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE)
    if r != 0:
        e = ctypes.get_errno()
        raise OSError(e, os.strerror(e), str(a))


def replace_folder(tmp, folder) -> None:
    """Put the complete folder ``tmp`` at ``folder`` (which may exist), atomically.

    With an existing ``folder`` the two are exchanged (:func:`exchange`) and the
    old contents, now at ``tmp``, are removed.  Where exchange is unsupported the
    old folder is first renamed aside (``.<name>.sr-old-...``), leaving a moment
    without a folder at the path; a killed process's aside folder is cleaned by
    the next save.
    """
    tmp, folder = Path(tmp), Path(folder)
    if not folder.exists():
        os.rename(tmp, folder)
    else:
        try:
            exchange(tmp, folder)
        except OSError as e:
            if e.errno not in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
                raise
            old = Path(tempfile.mkdtemp(prefix=temp_prefix(folder, OLD_TAG), dir=folder.parent))
            os.rename(folder, old / "x")
            os.rename(tmp, folder)
            tmp = old
        shutil.rmtree(tmp, ignore_errors=True)
    _fsync_dir(folder.parent)
