"""Expert review: word approval in the library, blind recognition studies, ELAN interchange.

* :mod:`core.model.reviews` (library data) -- per word and per target review status (``reviews.json`` beside a
  user's library; for the bundled or a read-only library in the user's data
  folder, see :func:`core.model.reviews.reviews_file`), carried into batch-retargeted libraries;
* :mod:`.study` -- a study spec and its trials in a seeded, blind order;
* :mod:`.session` -- the append-only session file (JSON lines, fsynced per
  answer), resume, recovery of damaged files, merging several sessions;
* :mod:`.stimuli` -- the motion a trial plays (standard, direct copy, retargeted);
* :mod:`.stats` -- recognition rates in the paper's Table 2 layout, Wilson
  intervals, Fleiss' kappa, confusion of perceived words;
* :mod:`.results` -- a study's results from its session files (``review-report``, the
  Review panel's results dialog);
* :mod:`.report` -- CSV and a self-contained HTML report;
* :mod:`.elan` -- ELAN ``.eaf`` export and import (pympi-ling).

Formats and use: ``docs/review.md``.
"""
