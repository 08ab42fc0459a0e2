"""The stages of the retargeting pipeline, each a function of one :class:`Job`.

Their order, and what each reads and writes, is declared once in
:data:`.sequence.STAGES`; every runner (:func:`.pipeline.retarget_steps`,
:func:`.incremental.retarget_update`, :class:`.stream.StreamRetargeter`) walks that list:

1. :func:`poses` -- forward kinematics of the source and of the direct copy;
2. :func:`analysis` -- key and secondary pairs and weights (:mod:`.analysis`),
   raised where the direct copy comes close on the target (``target_proximity``)
   or pushes a hand into the head (``avoid_head``);
3. :func:`ramp` -- the temporal ramp of the weights and the pairs it borrows
   (:mod:`.weights`);
4. :func:`pins` -- the user's contact pins replace the key pairs on their frames
   (:mod:`.pins`);
5. :func:`goals` -- which constraint each hand takes, and its key point's goal
   blended from the direct copy (:mod:`.goals`);
6. :func:`arms` -- the arm IK for those goals, then :func:`held_arms` for the
   hand-hand constraints whose other hand is held by the head (generators:
   one step per chunk of frames; the frames of each pass from :func:`arm_passes`
   and :func:`held_passes`), :func:`arm_trace` keeping the arms for :mod:`.incremental`;
   :func:`joints` -- (``joint_acc``) a smooth joint path where the solved arms
   jump in joint space (:mod:`.continuity`);
7. :func:`fingers` -- the finger IK for secondary pairs on a finger, then
   (``all_contacts``) for every other contact of the source
   (:func:`.contacts.finger_contacts`);
8. :func:`no_harm` -- (``do_no_harm``) back towards the direct copy where the
   solved pose keeps a source contact worse than it (:func:`.contacts.do_no_harm`);
9. :func:`follow` -- the stream state (the elbow the next call follows);
10. :func:`diagnostics` -- key errors, key-vector errors and relation dicts.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .analysis import RELATIONS, analyse, frame_relations, relation_weights
from .arms import intrusion, solve_arm, subpose
from .contacts import do_no_harm, finger_contacts
from .continuity import ease_switches, smooth_arm
from .fingerik import point_digit, solve_finger
from .goals import blend_to_direct, hand_goals, held_goals
from .guards import chest_goals
from .mapping import map_fixed
from .pins import apply_pins, check_pins, point_names
from .weights import ramp_tracks

if TYPE_CHECKING:
    from ..model.clip import ContactPin
    from ..model.kinematics import Pose
    from .analysis import RelationTrack
    from .arms import Context
    from .contacts import Contacts

#: frames per arm-IK call (one progress step each)
CHUNK = 1024


@dataclass
class Job:
    """One pipeline run: inputs, and what each stage leaves for the next.

    ``q_src`` (N, 70) sanitised source angles (rad), ``seg`` (N,) sequence ids
    (coherence never crosses from one to the next), ``state`` the stream state
    (last elbow per arm) or None, ``fps`` frames per second, ``pins`` the clip's
    contact pins.
    """

    # inputs (the runner sets them)
    ctx: Context
    q_src: np.ndarray
    seg: np.ndarray
    fps: float
    clip_pins: list[ContactPin]
    state: dict[str, tuple | None] | None = None
    trace: dict | None = None
    # what the stages leave (see each stage's ``writes`` in :data:`.sequence.STAGES`)
    Ps: Pose | None = None
    P_dir: Pose | None = None
    tracks: dict[str, RelationTrack] | None = None
    ramp_frames: int = 0
    pins: list[ContactPin] = field(default_factory=list)
    pin_warnings: list[str] = field(default_factory=list)
    goals: dict[str, dict[str, np.ndarray]] | None = None
    moved: dict[str, np.ndarray] | None = None
    q_out: np.ndarray | None = None
    arm_x: dict[str, np.ndarray] | None = None
    q_before_contacts: np.ndarray | None = None
    contacts: Contacts | None = None
    diag: dict | None = None

    def start_trace(self):
        """Keep what :mod:`.incremental` needs to redo some frames later: per side the
        elbow each solved frame passes on to the next (N, 3) and whether it was a hard
        frame (N,) bool; ``q_arms`` (N, 70) the angles after the arm stages."""
        self.trace = {s: {"chain_elbow": np.full((self.N, 3), np.nan), "hard": np.zeros(self.N, bool)}
                      for s in "rl"}

    @property
    def N(self):
        return self.q_src.shape[0]

    @property
    def pinned(self):
        """Per side (N,) bool: the hand's constraint is a user pin."""
        out = {}
        for s in "rl":
            rel = self.goals[s]["rel"]
            out[s] = np.zeros(self.N, bool)
            for name, t in self.tracks.items():
                out[s] |= (rel == name) & t.pinned
        return out


def poses(job):
    """Forward kinematics of the source and of the direct copy on the target."""
    job.Ps = job.ctx.forward(job.ctx.source, job.q_src)
    job.P_dir = job.ctx.forward(job.ctx.target, job.q_src)


def analysis(job):
    """Relation tracks of the source, with the extra weights the target needs."""
    ctx, st = job.ctx, job.ctx.settings
    tracks = analyse(job.Ps.points, ctx.hand_length, st.secondary_threshold, st.influence, st.full)
    extra = {}
    if st.target_proximity:
        # a relation is also a constraint where the direct copy brings the target's
        # points close although the source's are not (a big head, narrow shoulders)
        extra = relation_weights(job.P_dir.points, ctx.target_hand_length, st.influence, st.full)
    if st.avoid_head:
        intr = intrusion(ctx, job.Ps, job.P_dir)
        for side in "rl":
            rel = f"{side}-head"
            extra[rel] = np.maximum(extra.get(rel, 0.0), intr[side])
    for rel, w in extra.items():           # the tracks are the analysis's own: raised in place
        tracks[rel].weight = np.maximum(tracks[rel].weight, w)
    job.tracks = tracks


def ramp(job):
    """Weights fade in and out over at least 2 x ramp x fps + 1 frames."""
    job.ramp_frames = int(round(job.ctx.settings.ramp * job.fps))
    if job.ramp_frames > 0 and job.N > 1:
        ramp_tracks(job.tracks, job.seg, job.ramp_frames)


def pins(job):
    """The clip's contact pins become the key pairs of their frames; ``d1_own``."""
    job.pins, _, job.pin_warnings = check_pins(job.clip_pins, job.N, job.ctx.source)
    apply_pins(job.tracks, job.pins, job.Ps.points, job.seg, job.ramp_frames,
               job.ctx.settings.secondary_threshold, job.ctx.source)
    i = np.arange(job.N)
    for t in job.tracks.values():
        t.d1_own = np.linalg.norm(job.Ps.points[i, t.key_a] - job.Ps.points[i, t.key_b], axis=1)


def goals(job):
    """Each hand's key point and goal; the frames whose goal moved from the direct copy
    (with ``avoid_torso``, also those whose direct copy is in the chest: ``out_of_chest``;
    with ``joint_acc``, goals eased across key-pair switches on the approach)."""
    job.goals = hand_goals(job.tracks, job.Ps.points, job.P_dir.points)
    job.moved = blend_to_direct(job.goals, job.P_dir.points)
    if job.ctx.settings.joint_acc > 0:
        ease_switches(job)
    N = job.N
    chest = {s: np.zeros(N, bool) for s in "rl"}
    if job.ctx.settings.avoid_torso:
        chest = chest_goals(job.ctx, job.goals, job.moved, job.Ps, job.P_dir)
    job.q_out = job.q_src.copy()
    job.arm_x = {s: np.full((N, 4), np.nan) for s in "rl"}
    job.diag = {s: {"G": np.full(N, np.nan), "G_terms": np.full((N, 3), np.nan),
                    "key_error": np.full(N, np.nan), "key_vector_error": np.full(N, np.nan),
                    "unreachable": np.zeros(N, bool), "clamped": np.zeros(N, bool),
                    "solved": np.zeros(N, bool), "out_of_chest": chest[s],
                    "joint_smoothed": np.zeros(N, bool), "joint_window": np.zeros(N, bool), "joint_released": np.zeros(N, bool)}
                for s in "rl"}


def arm_passes(job):
    """The first arm pass: per side, the frames whose goal moved from the direct copy
    (generator of ``(side, frames)``; a runner solves all of them or only a span)."""
    for s in "rl":
        yield s, job.moved[s]


def held_passes(job):
    """The second arm pass: hand-hand constraints whose other hand is held by the head,
    one end fixed at that hand as solved (generator of ``(side, frames)``, each side's
    goals mapped when it is asked for)."""
    if not any(job.goals[s]["fixed_to_other"].any() for s in "rl"):
        return
    P_now = job.ctx.forward(job.ctx.target, job.q_out)
    for s in "rl":
        if job.goals[s]["fixed_to_other"].any():
            yield s, held_goals(job.goals, job.tracks["hands"], job.Ps.points, P_now.points, s)


def solve_passes(job, passes):
    """Arm IK of every ``(side, frames)`` of ``passes`` on all its frames (one step per chunk)."""
    for s, frames in passes:
        yield from _solve_frames(job, s, frames, job.P_dir)


def arms(job):
    """Arm IK for the goals mapped from the direct pose (one step per chunk)."""
    yield from solve_passes(job, arm_passes(job))


def held_arms(job):
    """Hand-hand constraints whose other hand is held by the head: one end fixed, at
    that hand as solved."""
    yield from solve_passes(job, held_passes(job))


def arm_trace(job):
    """With a trace: the angles after the arm stages (``q_arms``) and each arm's
    solution (``x``), from which :mod:`.incremental` takes the frames it does not solve."""
    if job.trace is not None:
        job.trace["q_arms"] = job.q_out.copy()
        for s in "rl":
            job.trace[s]["x"] = job.arm_x[s].copy()


def _solve_frames(job, s, frames, P_before):
    """Arm IK of side s for ``frames`` (sorted) in chunks, the elbow coherent from
    chunk to chunk and from the stream state; fills q_out and the diagnostics."""
    ctx, seg, state, N = job.ctx, job.seg, job.state, job.N
    g = job.goals[s]
    prev = None
    if state is not None and state.get(s) is not None and frames.size and frames[0] == 0:
        prev = (-1,) + tuple(state[s])
    for a in range(0, frames.size, CHUNK):
        fr = frames[a:a + CHUNK]
        if prev is not None and prev[0] >= 0 and seg[fr[0]] != seg[prev[0]]:
            prev = None
        breaks = np.zeros(fr.size, bool)
        # a solved frame after an unsolved one follows that frame's (direct) elbow
        ext = np.full((fr.size, 3), np.nan)
        gap = fr > 0
        if fr.size > 1:
            breaks[1:] = seg[fr[1:]] != seg[fr[:-1]]
            gap[1:] &= fr[1:] != fr[:-1] + 1
        if gap.any():
            gap &= seg[np.maximum(fr - 1, 0)] == seg[fr]
            if prev is not None and prev[0] == fr[0] - 1:
                gap[0] = False
            ext[gap] = P_before.positions[fr[gap] - 1, ctx.chains_t[s].elbow]
        sol = solve_arm(ctx, s, job.q_out, subpose(P_before, fr), job.Ps, g["k"], g["goal"], fr,
                        prev_elbow=None if prev is None else prev[1],
                        prev_x=None if prev is None else prev[2], breaks=breaks, prev_elbows=ext)
        if sol is not None:
            d = job.diag[s]
            d["G"][fr], d["G_terms"][fr] = sol.G, sol.terms
            d["unreachable"][fr], d["clamped"][fr] = sol.unreachable, sol.clamped
            d["solved"][fr] = True
            job.arm_x[s][fr] = np.concatenate([sol.rotvec, sol.psi[:, None]], 1)
            if job.trace is not None and sol.chain_elbow is not None:
                job.trace[s]["chain_elbow"][fr], job.trace[s]["hard"][fr] = sol.chain_elbow, sol.hard
            prev = (fr[-1], sol.E[-1].copy(), np.concatenate([sol.rotvec[-1], [sol.psi[-1]]]))
            if state is not None and fr[-1] == N - 1:
                state[s] = prev[1:]
        yield


def joints(job):
    """A smooth joint path where a solved arm accelerates faster than ``joint_acc``
    (:func:`.continuity.smooth_arm` on both arms; nothing where it is 0)."""
    if job.ctx.settings.joint_acc > 0 and job.N >= 3:
        for side in "rl":
            smooth_arm(job, side)


def fingers(job):
    """Finger IK for secondary pairs whose moving point is on a finger (not the finger
    carrying the key point), then for the other contacts of the source; updates q_out."""
    if not job.ctx.settings.finger_ik:
        return
    _secondary(job)
    if job.ctx.settings.all_contacts:
        job.q_before_contacts = job.q_out.copy()
        finger_contacts(job)


def no_harm(job):
    """Back towards the direct copy where a source contact is kept worse than by it."""
    if job.ctx.settings.do_no_harm:
        do_no_harm(job)
    else:
        for s in "rl":
            job.diag[s]["direct_blend"] = np.zeros(job.N)


def _secondary(job):
    """Finger IK for the paper's secondary pairs."""
    target, tracks, Ps, q_out = job.ctx.target, job.tracks, job.Ps, job.q_out
    if not any((tracks[r].sec_a >= 0).any() for r in ("r-head", "l-head", "hands")):
        return
    for s in "rl":
        g = job.goals[s]
        rel = g["rel"]
        for relname in ("r-head", "l-head", "hands"):
            t = tracks[relname]
            m = (rel == relname) & (t.sec_a >= 0) & (g["w"] >= 1.0)
            if relname == "hands":
                mine, other = (t.sec_a, t.sec_b) if s == "r" else (t.sec_b, t.sec_a)
                keymine = t.key_a if s == "r" else t.key_b
            else:
                mine, other, keymine = t.sec_a, t.sec_b, t.key_a
            if not m.any():
                continue
            for k in np.unique(mine[m]):
                fr = np.nonzero(m & (mine == k))[0]
                info = point_digit(target, int(k))
                if info is None or info[0] != s:
                    continue
                # do not move the finger that carries the key point
                kinfo = [point_digit(target, int(x)) for x in keymine[fr]]
                keep = np.array([ki is None or ki[1] != info[1] for ki in kinfo])
                fr = fr[keep]
                if fr.size == 0:
                    continue
                Pt = job.ctx.forward(target, q_out[fr])
                ii = np.arange(fr.size)
                goal, _ = map_fixed(Ps.points[fr, mine[fr]], Ps.points[fr, other[fr]],
                                    Pt.points[ii, other[fr]])
                q_out[fr], _ = solve_finger(target, q_out[fr], Pt, int(k), goal)


def follow(job):
    """The stream state: an arm free on the last frame leaves no elbow to follow."""
    if job.state is not None:
        for s in "rl":
            if not job.diag[s]["solved"][-1]:
                job.state[s] = None


def diagnostics(job):
    """Per-arm key errors, per-relation key-vector errors, the relation dicts."""
    N, diag, tracks = job.N, job.diag, job.tracks
    i_all = np.arange(N)
    Pt = job.ctx.forward(job.ctx.target, job.q_out)
    for s in "rl":
        g, d = job.goals[s], diag[s]
        k = np.maximum(g["k"], 0)
        has = (g["k"] >= 0) & (g["w"] > 0)
        err = np.linalg.norm(Pt.points[i_all, k] - g["goal"], axis=1)
        d["key_error"] = np.where(has, err, np.nan)
        d["goal"] = np.where(has[:, None], g["goal"], np.nan)
        d["key_point"] = np.where(has, g["k"], -1)
    for rel in RELATIONS:
        t = tracks[rel]
        e = np.linalg.norm(t.key_vector(Pt.points) - t.key_vector(job.Ps.points), axis=1)
        diag[f"{rel}_key_vector_error"] = np.where(t.weight > 0, e, np.nan)
    names = point_names(job.ctx.source)
    relations = [frame_relations(tracks, i, job.pins, names) for i in range(N)]
    for i in range(N):
        for r in relations[i]:
            r["key_vector_error"] = float(diag[f"{r['relation']}_key_vector_error"][i])
    diag["relations"] = relations
    diag["tracks"] = tracks
    diag["pin_warnings"] = job.pin_warnings
