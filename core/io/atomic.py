"""Atomic saves: temporary file (or folder) beside the target, fsync, rename.

Temporary names are recognisable -- ``.<name>.sr-tmp-<pid>-<random>`` (and
``.<name>.sr-old-<pid>-<random>`` for a folder being replaced) -- so that what a
killed process leaves behind is found and removed by the next save (or library
open) of the same target: :func:`clean_leftovers` removes such entries whose
process is gone, or that belong to this process id but are older than this
process.  Nothing else is ever deleted: a user's own ``.<name>.old`` stays.

Outputs are plain files: a path that exists and is a device, FIFO, socket,
folder or symbolic link is refused (:class:`OutputRefused`, one line naming it)
before anything is written -- a link is followed (its target replaced, the link
kept) only after :func:`follow_links` (``signretarget --follow-links``).  A write
that fails (full disk, ``File too large`` under ``ulimit -f``) raises ``OSError``
naming the file, and leaves the previous file as it was.

Folders are replaced with :func:`replace_folder`: the new folder is built
beside the old one and the two are exchanged in one atomic step
(``renameat2(RENAME_EXCHANGE)``, Linux 3.15+ on ext4, xfs, btrfs, tmpfs), so a
complete folder is at the path at every instant; the old one is then removed.
"""

from __future__ import annotations

import contextlib
import contextvars
import ctypes
import errno
import json
import os
import re
import shutil
import stat
import tempfile
import time
from pathlib import Path

from ..errors import FormatError, SignRetargetError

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


class OutputRefused(FormatError):
    """An output path that exists and is not a plain file (or is a link not to follow)."""


_FOLLOW = {"links": False}


def follow_links(on: bool = True) -> None:
    """Let outputs that are symbolic links be written through (their target replaced)."""
    _FOLLOW["links"] = bool(on)


def output_path(path, folder: bool = False) -> Path:
    """``path`` checked as an output: absent or a regular file (a folder with ``folder``);
    a symbolic link is refused unless :func:`follow_links` is on, then its target is
    returned (checked the same way).  Raises :class:`OutputRefused` naming the path."""
    path = Path(path)
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return path
    except (OSError, ValueError) as e:
        raise OutputRefused(f"cannot write here ({getattr(e, 'strerror', None) or e})",
                            path) from None
    if stat.S_ISLNK(st.st_mode):
        if not _FOLLOW["links"]:
            raise OutputRefused("is a symbolic link; not replacing it (signretarget "
                                "--follow-links writes to its target)", path)
        target = Path(os.path.realpath(path))
        if target == path or os.path.islink(target):
            raise OutputRefused("is a symbolic link that cannot be followed", path)
        return output_path(target, folder)
    if folder and stat.S_ISDIR(st.st_mode):
        return path
    if not stat.S_ISREG(st.st_mode):
        kind = ("a folder" if stat.S_ISDIR(st.st_mode) else
                "a FIFO" if stat.S_ISFIFO(st.st_mode) else
                "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode) else
                "a socket" if stat.S_ISSOCK(st.st_mode) else "not a regular file")
        raise OutputRefused(f"exists and is {kind}; not replacing it", path)
    return path


def final_name(path) -> Path:
    """``path`` as the user will see it: a folder being built (``.<name>.sr-tmp-...``)
    shown under its final name."""
    parts = []
    for part in Path(path).parts:
        m = _LEFTOVER.match(part)
        parts.append(m.group("name") if m else part)
    return Path(*parts) if parts else Path(path)


def _named(e: OSError, path) -> OSError:
    """``e`` naming ``path`` (the output, not its temporary sibling)."""
    return OSError(e.errno, e.strerror or str(e), str(final_name(path)))


# ---- staging: a command's outputs appear together, only when it succeeds ---------------------
class Stage:
    """Outputs written while a :func:`staged` block runs: each is complete and fsynced
    beside its target, and put in place only when the whole block succeeds."""

    def __init__(self):
        self.files = {}     # final path -> temporary sibling, in the order written
        self.folders = []   # (temporary folder, final folder)
        self.made = []      # folders created for staged outputs (removed on abort if empty)

    def parent(self, path: Path) -> None:
        missing = []
        p = path.parent
        while not p.exists() and p != p.parent:
            missing.append(p)
            p = p.parent
        path.parent.mkdir(parents=True, exist_ok=True)
        self.made += reversed(missing)

    def add_file(self, tmp, path: Path) -> None:
        old = self.files.pop(path, None)
        if old is not None:   # written twice: the last one wins
            _unlink(old)
        self.files[path] = Path(tmp)

    def commit(self) -> None:
        for path, tmp in list(self.files.items()):
            output_path(path)    # still a plain file (or absent)?
            os.replace(tmp, path)
            del self.files[path]
            _fsync_dir(path.parent)
        for tmp, folder in self.folders:
            _replace_folder_now(tmp, folder)
        self.folders = []

    def abort(self) -> None:
        for tmp in self.files.values():
            _unlink(tmp)
        for tmp, _ in self.folders:
            shutil.rmtree(tmp, ignore_errors=True)
        for d in reversed(self.made):
            try:
                d.rmdir()
            except OSError:
                pass
        self.files, self.folders, self.made = {}, [], []


_STAGE = contextvars.ContextVar("signretarget_stage", default=None)


@contextlib.contextmanager
def staged():
    """Stage every atomic write in the block (:func:`write_bytes_atomic`,
    :func:`replace_folder`); commit them all when it ends normally, drop them all
    (and the folders made for them) when it raises.  Nested blocks join the outer one.

    Example::

        with staged():
            clip.save(out)            # not at ``out`` yet
            character.save(char_out)
        # both in place now; had anything raised, neither would be
    """
    if _STAGE.get() is not None:
        yield _STAGE.get()
        return
    st = Stage()
    token = _STAGE.set(st)
    try:
        yield st
        _STAGE.reset(token)
        token = None
        st.commit()
    except BaseException:
        st.abort()
        raise
    finally:
        if token is not None:
            _STAGE.reset(token)


@contextlib.contextmanager
def unstaged():
    """Write through at once inside a :func:`staged` block: for an output a failing
    command means to leave (``info --write-mapping`` on a refused file writes the
    template to fill in)."""
    token = _STAGE.set(None)
    try:
        yield
    finally:
        _STAGE.reset(token)


def _unlink(p) -> None:
    try:
        os.unlink(p)
    except OSError:
        pass


def _in_temp_folder(path: Path) -> bool:
    """True inside a folder being built (a recognisable temporary sibling): private."""
    return any(_LEFTOVER.match(part) for part in path.parent.parts)


def write_bytes_atomic(path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see the old or the new file, never half.

    A failure at any point leaves the previous file untouched; leftovers of
    earlier killed saves of the same file are removed first.  ``path`` must be
    absent or a regular file (see :func:`output_path`); a failed write (full
    disk, file size limit) raises ``OSError`` naming ``path``.
    """
    path = output_path(path)
    stage = None if _in_temp_folder(path) else _STAGE.get()
    if stage is not None:
        stage.parent(path)
    else:
        path.parent.mkdir(parents=True, exist_ok=True)
    clean_leftovers(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=temp_prefix(path), suffix="", dir=path.parent)
    except OSError as e:
        raise _named(e, path) from None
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
                write_all(f.fileno(), data, final_name(path))
                os.fsync(f.fileno())
            except OSError as e:   # a full disk, EFBIG: name the file (WriteError is an OSError)
                raise e if isinstance(e, WriteError) else WriteError(final_name(path), e) from None
        if os.stat(tmp).st_size != len(data):
            raise WriteError(final_name(path), None)
        if stage is not None:
            stage.add_file(tmp, path)
            return
        os.replace(tmp, path)
    except BaseException as e:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if isinstance(e, OSError) and not isinstance(e, (FormatError, WriteError)):
            raise _named(e, path) from None
        raise
    _fsync_dir(path.parent)


def write_text_atomic(path, text: str) -> None:
    write_bytes_atomic(path, text.encode("utf-8"))


def write_json_atomic(path, obj, indent=1) -> None:
    text = json.dumps(obj, indent=indent, ensure_ascii=False, allow_nan=False)
    write_text_atomic(path, text + "\n")


def make_temp_folder(path) -> Path:
    """A new empty temporary sibling folder of ``path`` (recognisable, see the module doc)."""
    path = output_path(path, folder=True)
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
    stage = None if _in_temp_folder(folder) else _STAGE.get()
    if stage is not None:
        stage.folders.append((tmp, folder))
        return
    _replace_folder_now(tmp, folder)


def _replace_folder_now(tmp: Path, folder: Path) -> None:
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
