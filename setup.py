"""Package layout for setuptools; everything else is in pyproject.toml.

The user guide is written in ``docs/guide`` and installed as the package data
folder ``resources/guide`` (``app.help.guide_dir`` finds either).
"""

from setuptools import find_packages, setup

setup(
    packages=find_packages(include=["core", "core.*", "app", "app.*", "resources", "resources.*"])
    + ["resources.guide"],
    package_dir={"resources.guide": "docs/guide"},
    package_data={"resources.guide": ["*.md", "images/*.png"]},
)
