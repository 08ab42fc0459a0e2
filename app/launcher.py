"""Entry point of ``signretarget``: no arguments opens the GUI, otherwise the CLI."""

from __future__ import annotations

import sys


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ("gui",):
        from .main_window import run
        return run(argv[1:])
    from core.cli import main as cli_main
    return cli_main(argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
