"""The ``signretarget`` command line (everything but the GUI).

Each subcommand lives in its own module ``core/cli/cmd_<name>.py`` with a
``register(subparsers)`` function that adds its parser and sets
``func=run`` where ``run(args) -> int``.
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import re
import sys
import traceback
from pathlib import Path

from .. import formats  # noqa: F401  (installs the format registry behind get_character)
from ..errors import SignRetargetError
from ..io.atomic import staged

PROG = "signretarget"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Retarget sign language motion between characters while preserving "
                    "hand-to-head and hand-to-hand contacts (Ge et al., WSCG 2005). "
                    "Run without arguments to open the desktop application.")
    from .. import __version__
    p.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    p.add_argument("--debug", action="store_true",
                   help="show the Python traceback when a command fails (for bug reports)")
    p.add_argument("--follow-links", action="store_true",
                   help="an output path that is a symbolic link is written through to its "
                        "target (default: refused)")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    from . import __path__ as here
    for m in sorted(pkgutil.iter_modules(here), key=lambda m: m.name):
        if m.name.startswith("cmd_"):
            importlib.import_module(f"{__name__}.{m.name}").register(sub)
    return p


def main(argv=None) -> int:
    """Run one subcommand; returns the exit status.

    0 success; 2 bad input (a malformed or unreadable file, a bad value: one
    line naming the file and the problem); 1 an internal error (one line, and
    the traceback with ``--debug``); 130 interrupted.  No traceback is printed
    without ``--debug``.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in argv
    argv = [a for a in argv if a != "--debug"]
    from ..io.atomic import follow_links
    follow_links("--follow-links" in argv)
    argv = [a for a in argv if a != "--follow-links"]
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        if args.command in UNSTAGED:
            return int(args.func(args) or 0)
        with staged():   # outputs appear together, and only when the command succeeds
            status = int(args.func(args) or 0)
            if status != 0:
                raise _Failed(status)
        return status
    except _Failed as f:
        return f.status
    except KeyboardInterrupt:
        _say(f"{PROG}: interrupted")
        return 130
    except BrokenPipeError:
        _quiet_stdout()
        return 0
    except Exception as e:   # noqa: BLE001 -- the one place that turns errors into exit codes
        if debug:
            traceback.print_exc()
        status, line = classify(e, _inputs(args))
        _say(f"{PROG}: error: {line}")
        return status


#: commands whose outputs are written as they go (a batch resumes from the clips it wrote;
#: a capture keeps what was recorded); every other command stages its outputs
#: (:func:`core.io.atomic.staged`) and commits them only when it succeeds
UNSTAGED = {"batch", "capture", "emulate"}


class _Failed(Exception):
    """A command returned a failure status: its staged outputs are dropped."""

    def __init__(self, status: int):
        super().__init__(status)
        self.status = status


#: exceptions that mean "this input cannot be used" rather than "the program is wrong"
BAD_INPUT = (SignRetargetError, ValueError, MemoryError, RecursionError, OverflowError,
             UnicodeError)


def classify(e: BaseException, inputs: list) -> tuple:
    """(exit status, one-line message) for an exception escaping a subcommand."""
    if isinstance(e, SignRetargetError):
        return 2, str(e)
    name = inputs[0] if len(inputs) == 1 else None
    if isinstance(e, OSError):
        where = e.filename if e.filename is not None else name
        what = e.strerror or str(e) or type(e).__name__
        return (2 if where is not None else 1), (f"{where}: {what}" if where else what)
    problem = {MemoryError: "not enough memory (the input is too large)",
               RecursionError: "the input is nested too deeply"}.get(type(e)) or str(e) or type(e).__name__
    prefix = f"{name}: " if name else (f"{', '.join(inputs)}: " if inputs else "")
    if isinstance(e, BAD_INPUT):
        return 2, f"{prefix}{problem}"
    return 1, (f"internal error ({type(e).__name__}: {problem}) while processing "
               f"{', '.join(inputs) or 'the command'}; run with --debug for the traceback")


def _inputs(args) -> list:
    """The file names given on the command line (for messages)."""
    out = []
    for k, v in sorted(vars(args).items()):
        vals = v if isinstance(v, list) else [v]
        out += [str(x) for x in vals if isinstance(x, (str, Path)) and k != "command"
                and _looks_like_file(str(x))]
    return out


def _looks_like_file(s: str) -> bool:
    return "/" in s or "." in Path(s).name or _exists(s)


def _exists(s: str) -> bool:
    try:
        return os.path.exists(s)
    except (ValueError, UnicodeError):
        return False


def _say(line: str) -> None:
    """Print one line to stderr, whatever characters it holds."""
    line = re.sub(r"[\x00-\x1f\x7f]", lambda m: f"\\x{ord(m.group()):02x}",
                  line.replace("\r", " ").replace("\n", " "))
    enc = getattr(sys.stderr, "encoding", None) or "utf-8"
    try:
        sys.stderr.write(line.encode(enc, "backslashreplace").decode(enc, "replace") + "\n")
        sys.stderr.flush()
    except (OSError, ValueError):
        pass


def _quiet_stdout() -> None:
    """After a broken pipe, point stdout at /dev/null so the exit flush cannot fail."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
