"""SignRetarget desktop application (PySide6 + pyvistaqt)."""
