"""The data model: skeleton, characters, clips, sign libraries, and their kinematics.

* :mod:`~core.model.skeleton` -- the 51-joint tree, channel layout, mirror convention.
* :mod:`~core.model.transforms` -- rotations (Euler, matrices, rotation vectors).
* :mod:`~core.model.kinematics` -- forward kinematics and sensitive-point positions.
* :mod:`~core.model.character` / :mod:`~core.model.character_builder` -- a character
  (offsets, limits, sensitive points, proportions) and how one is built.
* :mod:`~core.model.characters` -- finding characters by name or file.
* :mod:`~core.model.clip` -- a captured or retargeted word (joint angles over time).
* :mod:`~core.model.library` -- a sign library (an index of clips).
* :mod:`~core.model.reviews` -- the word reviews of a library (``reviews.json``).
"""
