"""SignRetarget desktop application (PySide6 + pyvistaqt).

Importing the package selects PySide6 for every qtpy-based library (pyvistaqt,
superqt), which otherwise tries PyQt5 first.
"""

import os

os.environ.setdefault("QT_API", "pyside6")
