"""Moved: the word reviews of a library are library data, now :mod:`core.model.reviews`
(so ``core.batch`` carries them into its output without importing ``core.review``).

This old name is the same module object, for code written before the move; new code
imports ``core.model.reviews``.
"""

import sys

from ..model import reviews as _reviews

sys.modules[__name__] = _reviews
