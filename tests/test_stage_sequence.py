"""One declared stage sequence (core.retarget.sequence.STAGES), run by the three runners.

The whole-clip pipeline, the incremental updater and the streaming retargeter walk
the same list, each choosing only its frames and what it keeps; they agree on a
word within their documented equalities (incremental = whole clip bit for bit, a
stream frame = that frame retargeted as a one-frame clip with the stream state);
and the "add a stage" recipe (one entry in a copy of the list) runs in all three.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from core.model.characters import get_character
from core.model.clip import Clip, ContactPin
from core.model.library import bundled_library
from core.retarget import RetargetSettings, incremental, pipeline, retarget, stream
from core.retarget.arms import Context
from core.retarget.incremental import edited_frames, retarget_update
from core.retarget.sequence import ARM, FRAME, PLAIN, REPORT, STAGES, TEMPORAL, Stage, check, inserted, wrapped
from core.retarget.stream import StreamRetargeter

JOE = get_character("Joe")
TARGET = get_character("Lisa")
WORD = "CHIN"


def _run(gen):
    while True:
        try:
            next(gen)
        except StopIteration as stop:
            return stop.value


def _recording(log):
    def wrap(stage, fn):
        def run(job):
            log.append(stage.name)
            return fn(job)
        return run
    return wrap


def _edited(clip):
    d = clip.dof.copy()
    d[10:14, [40, 41, 52]] += 0.3
    return clip.copy(dof=d)


def _same(x, y):
    """Angles, per-arm diagnostics and relation dicts of two results bit for bit equal."""
    assert np.array_equal(x.clip.dof, y.clip.dof)
    for s in "rl":
        assert x.diagnostics[s].keys() == y.diagnostics[s].keys()
        for k, v in x.diagnostics[s].items():
            assert np.array_equal(v, y.diagnostics[s][k], equal_nan=True), (s, k)
    assert x.diagnostics["relations"] == y.diagnostics["relations"]


@pytest.fixture(scope="module")
def clip():
    return bundled_library().load(WORD)


def test_the_sequence_is_declared_once_and_consistent():
    check(STAGES)                           # every read set by the runner or an earlier stage
    names = [s.name for s in STAGES]
    assert names[:2] == ["poses", "analysis"] and names[-1] == "diagnostics"
    assert {s.kind for s in STAGES} == {FRAME, TEMPORAL, ARM, REPORT, PLAIN}
    # no runner names a stage of its own: they all walk the list
    for mod in (pipeline, incremental, stream):
        src = inspect.getsource(mod)
        for s in STAGES:
            assert f"stages.{s.name}(" not in src, (mod.__name__, s.name)
    with pytest.raises(ValueError, match="before any stage writes it"):
        check(STAGES[2:])                   # the ramp reads the tracks nobody made
    with pytest.raises(ValueError, match="no Job field"):
        Stage("bad", lambda job: None, reads=("nothing",), writes=())


def test_the_three_runners_run_the_declared_sequence(clip):
    names = [s.name for s in STAGES]
    whole = []
    prev = retarget(clip, JOE, TARGET, sequence=wrapped(STAGES, _recording(whole)))
    assert whole == names

    new = _edited(clip)
    inc = []
    up = retarget_update(prev, new, JOE, TARGET, edited_frames(clip, new),
                         sequence=wrapped(STAGES, _recording(inc)))
    assert up.full == ""
    assert inc == names                     # FRAME stages on the edited frames, the others on the window

    st = RetargetSettings(g_good=0.95)
    live = []
    sr = StreamRetargeter(JOE, TARGET, st, sequence=wrapped(STAGES, _recording(live)))
    sr.step(clip.dof[5])
    assert live == [s.name for s in STAGES if s.kind not in (TEMPORAL, REPORT)]
    sr.frame_info()
    assert live == [s.name for s in STAGES if s.kind != TEMPORAL]


def test_the_three_runners_agree_on_a_word(clip):
    """Incremental = whole clip bit for bit; each stream frame = that frame as a one-frame
    clip through the whole-clip runner with the stream state carried, bit for bit."""
    new = _edited(clip)
    prev = retarget(clip, JOE, TARGET)
    up = retarget_update(prev, new, JOE, TARGET, edited_frames(clip, new))
    assert up.full == "" and up.window[1] - up.window[0] + 1 <= new.n_frames
    _same(up.result, retarget(new, JOE, TARGET))

    st = RetargetSettings(g_good=0.95)
    sr = StreamRetargeter(JOE, TARGET, st)
    ctx, state = Context(sr.source, sr.target, st), {}
    for q in clip.dof[::6]:
        got = sr.step(q).copy()
        res = _run(pipeline.retarget_steps(Clip(dof=q[None], fps=100.0), JOE, TARGET, st, state, ctx))
        assert np.array_equal(got, res.clip.dof[0])


DOF = 33          # a column the inserted stage moves (on every frame, after every other angle stage)
DELTA = 0.01


def _nudge(job):
    """The recipe's stage: a trivial frame-by-frame change of the angles."""
    job.q_out[:, DOF] += DELTA


NUDGE = Stage("nudge", _nudge, reads=("q_out",), writes=("q_out",))


def test_recipe_add_a_stage_runs_in_all_three_runners(clip):
    seq = inserted(STAGES, NUDGE, after="follow")
    assert [s.name for s in seq].index("nudge") == [s.name for s in seq].index("follow") + 1
    assert [s.name for s in STAGES].count("nudge") == 0        # the declared list is untouched

    base = retarget(clip, JOE, TARGET)
    with_stage = retarget(clip, JOE, TARGET, sequence=seq)
    expect = base.clip.dof.copy()
    expect[:, DOF] += DELTA
    assert np.array_equal(with_stage.clip.dof, expect)

    new = _edited(clip)
    up = retarget_update(with_stage, new, JOE, TARGET, edited_frames(clip, new), sequence=seq)
    assert up.full == ""
    _same(up.result, retarget(new, JOE, TARGET, sequence=seq))

    st = RetargetSettings(g_good=0.95)
    plain, nudged = StreamRetargeter(JOE, TARGET, st), StreamRetargeter(JOE, TARGET, st, sequence=seq)
    for q in clip.dof[::9]:
        a, b = plain.step(q).copy(), nudged.step(q).copy()
        a[DOF] += DELTA
        assert np.array_equal(a, b)


class _Watched:
    """A job as one stage sees it: reading or writing a Job field the stage does not
    declare (``reads`` + ``writes``; ``writes`` for assignment) is recorded."""

    _DERIVED = {"N": (), "pinned": ("goals", "tracks")}     # the frame count: every stage's given

    def __init__(self, job, stage, bad):
        object.__setattr__(self, "_job", job)
        object.__setattr__(self, "_stage", stage)
        object.__setattr__(self, "_bad", bad)

    def __getattr__(self, name):
        st = self._stage
        for f in self._DERIVED.get(name, (name,)):
            if f in _FIELDS and f not in st.reads + st.writes:
                self._bad.add((st.name, "reads", f))
        return getattr(self._job, name)

    def __setattr__(self, name, value):
        if name not in self._stage.writes:
            self._bad.add((self._stage.name, "writes", name))
        setattr(self._job, name, value)


from dataclasses import fields as _dc_fields  # noqa: E402

from core.retarget.stages import Job  # noqa: E402

_FIELDS = {f.name for f in _dc_fields(Job)}


def test_stages_touch_only_the_fields_they_declare(clip):
    """Every stage, run by each runner, reads and writes only its declared Job fields."""
    bad = set()

    def wrap(stage, fn):
        def run(job):
            return fn(_Watched(job, stage, bad))
        return run

    seq = wrapped(STAGES, wrap)
    pinned = clip.copy()
    pinned.pins = [ContactPin("r_carpal_distal_phalanx_2_tip", "menton_pt", 3, 12, name="p")]
    for c in (clip, pinned):
        prev = retarget(c, JOE, TARGET, sequence=seq)
        new = _edited(c)
        assert retarget_update(prev, new, JOE, TARGET, edited_frames(c, new), sequence=seq).full == ""
    sr = StreamRetargeter(JOE, TARGET, sequence=seq)
    for q in clip.dof[::10]:
        sr.step(q)
    sr.frame_info()
    assert sorted(bad) == [], "; ".join(map(str, sorted(bad)))
