"""Automatic evaluation of retargeting: contact metrics, a recognizer standing in for a viewer, reports.

* :mod:`.metrics` -- per-frame key-vector error, pair preservation, penetration,
  hand-shape deviation, joint-limit violations and jitter of a target clip
  against its source clip;
* :mod:`.features` -- scale-normalised per-frame features of a clip (contacts,
  hand shape, hand orientation) for the recognizer;
* :mod:`.recognizer` -- nearest-word classification by dynamic time warping
  with rejection;
* :mod:`.evaluate` -- the paper's Table 2 (recognition before / after
  retargeting per target) plus contact-error statistics; its sides run in
  :mod:`.sides` (in this process or a pool), and both compute a side's statistics
  with :mod:`.summary`;
* :mod:`.report` -- JSON and a self-contained HTML report with inline SVG plots.

What this measures and what it cannot: ``docs/evaluation.md``.
"""
