"""The ``signretarget`` command line (everything but the GUI).

Each subcommand lives in its own module ``core/cli/cmd_<name>.py`` with a
``register(subparsers)`` function that adds its parser and sets
``func=run`` where ``run(args) -> int``.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from ..errors import SignRetargetError

PROG = "signretarget"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Retarget sign language motion between characters while preserving "
                    "hand-to-head and hand-to-hand contacts (Ge et al., WSCG 2005). "
                    "Run without arguments to open the desktop application.")
    from .. import __version__
    p.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    from . import __path__ as here
    for m in sorted(pkgutil.iter_modules(here), key=lambda m: m.name):
        if m.name.startswith("cmd_"):
            importlib.import_module(f"{__name__}.{m.name}").register(sub)
    return p


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except SignRetargetError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
