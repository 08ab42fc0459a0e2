"""The version of SignRetarget, in one place.

Read by ``signretarget --version``, the window's About box and every file's
provenance (``software``).  The package metadata in ``pyproject.toml`` takes its
version from here (``[tool.setuptools.dynamic]``).
"""

__version__ = "0.2.0"


def software() -> str:
    """The string written into a saved file's provenance."""
    return f"signretarget {__version__}"
