"""The session model: what the app has open (word or file, its document, source and
target characters, the latest retargeted result, the library and its reviews) with change
events, without Qt.  The window and every panel read it and subscribe to it; headless
code (tests, scripts) can drive one without a window.
"""

from .events import Event
from .model import RESULT_INCREMENTAL, RESULT_WHOLE, Session

__all__ = ["Event", "RESULT_INCREMENTAL", "RESULT_WHOLE", "Session"]
