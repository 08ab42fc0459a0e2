"""A published benchmark: export the library, characters, contact labels and metric definitions as plain files,
and score another method's results (BVH or ``.sgclip``) with the same code as ``signretarget evaluate``.

* :mod:`.export` -- ``signretarget benchmark export DIR``;
* :mod:`.score` -- ``signretarget benchmark score THEIRS --against DIR``.

Protocol: the ``README.md`` that :func:`.export.export` writes (``docs/evaluation.md``).

(Not the speed benchmarks -- ``signretarget bench``, ``bench-capture`` -- which are
developer tools of the checkout, ``tools/bench_*.py``.)
"""
