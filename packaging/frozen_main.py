"""Entry point of the frozen application (PyInstaller): ``signretarget`` as installed."""

import multiprocessing
import sys

from app.launcher import main

if __name__ == "__main__":
    multiprocessing.freeze_support()   # a worker process of a frozen app runs this file too
    sys.exit(main())
