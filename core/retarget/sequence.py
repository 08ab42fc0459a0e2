"""The one declared sequence of retargeting stages, which every runner walks.

:data:`STAGES` lists the stages of :mod:`.stages` in order, each a :class:`Stage`
with what it reads from and writes to the :class:`.stages.Job` and its kind.  The
three runners run this list (or a copy given to them as ``sequence``) and choose
only which frames to compute and what to keep, never their own order:

* :func:`.pipeline.retarget_steps` (whole clip) runs every stage on every frame;
  ``progress`` stages and each chunk of an :data:`ARM` stage are its progress steps;
* :func:`.incremental.retarget_update` takes the :data:`FRAME` stages from its
  per-frame cache (computed again on the edited frames only), solves an
  :data:`ARM` stage's passes (:attr:`Stage.passes`) only on the span an edit can
  change, runs the other stages on a window and splices the frames that can change;
* :class:`.stream.StreamRetargeter` (one frame at a time) skips the
  :data:`TEMPORAL` stages (one frame has no neighbours: they do nothing on one
  frame) and runs the :data:`REPORT` stages only when
  :meth:`~.stream.StreamRetargeter.frame_info` asks.

Adding a stage: write its function ``f(job)`` (in :mod:`.stages` or its own module,
returning None, or a generator yielding progress steps), give it the Job fields it
fills (a new field on :class:`.stages.Job` if it leaves something new), and add one
``Stage(...)`` entry to :data:`STAGES` at its place.  A stage that works frame by
frame and runs in the middle of the list is :data:`PLAIN`; :data:`FRAME` stages must
come first and are cached by the incremental updater (its cache keeps ``Ps``,
``P_dir`` and ``tracks``: a FRAME stage writing other fields needs a cache rule in
:func:`.incremental._frame_cache`).  A stage that reads other frames than its own is
:data:`TEMPORAL`, and its reach (how many frames it carries a change) belongs in
:func:`.incremental.reach`, or the incremental result will not equal the whole clip.
``tests/test_stage_sequence.py`` shows the recipe: a stage inserted into a copy of
the list runs in all three runners.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, fields, replace

from . import stages
from .stages import Job

#: frame by frame and first: the poses and analysis the other stages build on
#: (the incremental updater caches them for the whole clip)
FRAME = "frame"
#: reads other frames than its own (the stream, one frame at a time, skips it)
TEMPORAL = "temporal"
#: an arm-IK pass: :attr:`Stage.passes` gives the frames, the runner solves them
ARM = "arm"
#: diagnostics for the caller, read by no other stage (the stream runs it on demand)
REPORT = "report"
#: every other stage: frame by frame, run as it is by every runner
PLAIN = "plain"
KINDS = (FRAME, TEMPORAL, ARM, REPORT, PLAIN)

#: the Job fields a runner sets before the first stage
INPUTS = ("ctx", "q_src", "seg", "fps", "clip_pins", "state", "trace")
#: Job fields whose default is a valid value for a stage that reads them when the
#: stage writing them is skipped (``ramp_frames`` 0: no ramp, the stream's case)
DEFAULTS = ("ramp_frames",)


@dataclass(frozen=True)
class Stage:
    """One step of the retargeting: ``run(job)`` reads the Job fields ``reads`` and
    writes ``writes``.  ``run`` returns None, or a generator that yields once per
    progress step (the arm IK's chunks).  ``kind``: one of :data:`KINDS`.
    ``passes`` (``ARM`` only): ``passes(job)`` yields ``(side, frames)`` to solve,
    each computed when asked for (the second pass's goals depend on the first's
    arms).  ``progress``: the whole-clip runner reports one progress step after it."""

    name: str
    run: Callable[[Job], Iterator | None]
    reads: tuple[str, ...]
    writes: tuple[str, ...]
    kind: str = PLAIN
    passes: Callable[[Job], Iterable[tuple]] | None = None
    progress: bool = False

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"stage {self.name!r}: kind must be one of {KINDS}, got {self.kind!r}")
        if (self.kind == ARM) != (self.passes is not None):
            raise ValueError(f"stage {self.name!r}: an arm stage, and only one, has passes")
        known = {f.name for f in fields(Job)}
        unknown = [f for f in self.reads + self.writes if f not in known]
        if unknown:
            raise ValueError(f"stage {self.name!r}: no Job field {unknown[0]!r}")


def _of_stages(name: str) -> Callable:
    """The function ``name`` of :mod:`.stages`, looked up when it runs (so a test that
    replaces ``stages.<name>`` replaces the stage in every runner)."""
    def run(job):
        return getattr(stages, name)(job)
    fn = getattr(stages, name)
    run.__name__, run.__qualname__, run.__doc__ = name, f"stages.{name}", fn.__doc__
    return run


_ARM_WRITES = ("q_out", "arm_x", "diag", "state", "trace")

#: the retargeting, in order (see :mod:`.stages` for what each stage does)
STAGES: tuple[Stage, ...] = (
    Stage("poses", _of_stages("poses"), reads=("ctx", "q_src"), writes=("Ps", "P_dir"), kind=FRAME),
    Stage("analysis", _of_stages("analysis"), reads=("ctx", "Ps", "P_dir"), writes=("tracks",), kind=FRAME),
    Stage("ramp", _of_stages("ramp"), reads=("ctx", "fps", "seg", "tracks"), writes=("ramp_frames", "tracks"),
          kind=TEMPORAL),
    Stage("pins", _of_stages("pins"), reads=("ctx", "clip_pins", "Ps", "seg", "ramp_frames", "tracks"),
          writes=("pins", "pin_warnings", "tracks")),
    Stage("goals", _of_stages("goals"), reads=("ctx", "q_src", "tracks", "Ps", "P_dir", "seg", "fps", "ramp_frames"),
          writes=("goals", "moved", "q_out", "arm_x", "diag"), progress=True),
    Stage("arms", _of_stages("arms"), reads=("ctx", "seg", "state", "goals", "moved", "Ps", "P_dir", "q_out"),
          writes=_ARM_WRITES, kind=ARM, passes=_of_stages("arm_passes")),
    Stage("held_arms", _of_stages("held_arms"),
          reads=("ctx", "seg", "state", "goals", "tracks", "Ps", "P_dir", "q_out"),
          writes=_ARM_WRITES + ("goals",), kind=ARM, passes=_of_stages("held_passes")),
    Stage("arm_trace", _of_stages("arm_trace"), reads=("q_out", "arm_x", "trace"), writes=("trace",)),
    Stage("joints", _of_stages("joints"), reads=("ctx", "fps", "seg", "goals", "Ps", "P_dir", "q_out", "arm_x", "diag"),
          writes=("q_out", "arm_x", "diag"), kind=TEMPORAL, progress=True),
    Stage("fingers", _of_stages("fingers"), reads=("ctx", "tracks", "goals", "Ps", "seg", "ramp_frames", "q_out"),
          writes=("q_out", "q_before_contacts", "contacts", "diag")),
    Stage("no_harm", _of_stages("no_harm"),
          reads=("ctx", "q_src", "Ps", "P_dir", "seg", "ramp_frames", "tracks", "goals", "q_out", "q_before_contacts",
                 "contacts", "diag"),
          writes=("q_out", "diag")),
    Stage("follow", _of_stages("follow"), reads=("state", "diag"), writes=("state",), progress=True),
    Stage("diagnostics", _of_stages("diagnostics"), reads=("ctx", "goals", "tracks", "Ps", "pins", "pin_warnings",
                                                    "q_out", "diag"),
          writes=("diag",), kind=REPORT),
)


def check(sequence) -> tuple[Stage, ...]:
    """``sequence`` as a tuple, after checking it: unique names, FRAME stages first,
    and every field a stage reads set by the runner or by a stage before it."""
    sequence = tuple(sequence)
    names = [s.name for s in sequence]
    if len(set(names)) != len(names):
        raise ValueError(f"stage names repeat: {names}")
    kinds = [s.kind for s in sequence]
    if FRAME in kinds and any(k != FRAME for k in kinds[:max(i for i, k in enumerate(kinds) if k == FRAME)]):
        raise ValueError("the frame-by-frame (FRAME) stages must come first")
    have = set(INPUTS) | set(DEFAULTS)
    for s in sequence:
        missing = [f for f in s.reads if f not in have]
        if missing:
            raise ValueError(f"stage {s.name!r} reads {missing[0]!r} before any stage writes it")
        have.update(s.writes)
    return sequence


def run(stage: Stage, job: Job) -> Iterator:
    """Run one stage on ``job``: a generator yielding its progress steps (none for most)."""
    out = stage.run(job)
    if out is not None:
        yield from out


def inserted(sequence, stage: Stage, after: str) -> tuple[Stage, ...]:
    """A copy of ``sequence`` with ``stage`` after the stage named ``after``."""
    sequence = tuple(sequence)
    i = [s.name for s in sequence].index(after)
    return check(sequence[:i + 1] + (stage,) + sequence[i + 1:])


def wrapped(sequence, wrap) -> tuple[Stage, ...]:
    """A copy of ``sequence`` with every stage's ``run`` (and ``passes``) replaced by
    ``wrap(stage, fn)`` (for tests and profiling: what runs, how long)."""
    return tuple(replace(s, run=wrap(s, s.run), passes=None if s.passes is None else wrap(s, s.passes))
                 for s in sequence)


check(STAGES)

__all__ = ["ARM", "FRAME", "KINDS", "PLAIN", "REPORT", "STAGES", "TEMPORAL", "Stage", "check", "inserted",
           "run", "wrapped"]
