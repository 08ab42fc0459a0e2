"""What the engine takes and gives: :class:`RetargetSettings`, :class:`RetargetResult`
and the direct copy (:func:`direct`).  Below every runner (:mod:`.pipeline`,
:mod:`.incremental`, :mod:`.stream`) and :mod:`.api`, which re-exports them."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from ..model.clip import Clip


@dataclass
class RetargetSettings:
    """Parameters of the method; defaults are the paper's where it gives them.

    Lengths in metres.  ``secondary_threshold`` is the paper's "d2 <= 3" read as
    3 cm.  A relation (hands, hand-head) becomes a constraint when its key
    distance d1 is within ``influence`` hand lengths of the source hand; its
    weight ramps smoothly from 1 (at ``full`` hand lengths) to 0.  ``avoid_head``
    subtracts from G, while searching, 20 per metre that a hand point goes deeper
    into the target's head than it was in the source's (plus 2 mm), so a hand on
    a larger head tilts to follow its surface instead of sinking into it.
    ``avoid_torso`` does the same for the hand and the forearm against the
    target's chest (the rounded box the evaluation measures), beyond the depth
    the source's hand and forearm had in the source's chest, and gives a hand
    that no constraint moves a goal out of the chest where the direct copy puts
    it deeper there than the source (see :mod:`.guards`).
    ``target_proximity`` also makes a relation a constraint where the direct copy
    brings the target's points within the influence distance (in target hand
    lengths) although the source's are farther: the approach to the forehead
    then keeps its distance from a child's large nose instead of brushing it.
    ``ramp`` (seconds): a constraint's weight never rises or falls within fewer
    than 2 ramp x fps + 1 frames (frames at full weight keep it).
    ``g_good``: the arm IK keeps the source hand orientation (searching only the
    swivel) where that already gives G >= g_good; the live stream uses 0.95.
    ``contact`` (source hand lengths): a pair of sensitive points this close on
    the source is a contact; ``all_contacts`` holds every contact beside the key
    pairs (finger IK), ``do_no_harm`` takes an arm back towards the direct copy
    where the solved pose keeps a contact worse than the direct copy does
    (see :mod:`core.retarget.contacts`).
    ``joint_acc`` (deg/s^2): around solved arm frames whose joint acceleration is
    above it, the arm is re-solved for a smooth joint path with the key point kept
    on its goal (:mod:`core.retarget.continuity`); 0 turns it off.
    """

    method: str = "paper"          # "paper" or "direct"
    alpha: float = 0.8
    beta: float = 0.15
    gamma: float = 0.05
    secondary_threshold: float = 0.03
    influence: float = 0.6         # x source hand length
    full: float = 0.3              # x source hand length
    smooth: bool = True            # temporal coherence (prefer previous solution, no swivel flips)
    finger_ik: bool = True
    avoid_head: bool = True        # keep the hand out of the head (beyond the paper)
    avoid_torso: bool = True       # keep hand and forearm out of the chest (beyond the paper)
    target_proximity: bool = True  # also constrain where the direct copy comes close on the target
    ramp: float = 0.1              # seconds: constraints fade in/out over at least 2 x ramp
    g_good: float = 0.99           # IK: keep the source hand orientation when G is at least this
    contact: float = 0.08          # x source hand length: a source pair this close is a contact (1.5 cm on Joe)
    all_contacts: bool = True      # every source contact held (finger IK beside the key pairs)
    do_no_harm: bool = True        # never keep a source contact worse than the direct copy
    joint_acc: float = 25000.0     # deg/s^2: solved arms accelerating faster in joint space are smoothed (0: off)

    def __post_init__(self):
        if self.method not in ("paper", "direct"):
            raise ValueError(f"method must be 'paper' or 'direct', got {self.method!r}")
        for k in ("alpha", "beta", "gamma", "secondary_threshold", "influence", "full", "ramp", "g_good",
                  "contact", "joint_acc"):
            v = getattr(self, k)
            if not np.isfinite(v) or v < 0:
                raise ValueError(f"{k} must be a non-negative number, got {v!r}")
        if self.full > self.influence:
            raise ValueError("full must not exceed influence")

    def to_dict(self):
        return asdict(self)


@dataclass
class RetargetResult:
    """The retargeted clip and per-frame diagnostics.

    ``diagnostics`` holds arrays over frames (see ``frame_info`` for one frame):
    ``relations`` (list per frame of dicts: relation, key pair names, d1, secondary
    pair names, d2, weight), and per arm side ``"l"``/``"r"``: ``G``, ``G_terms``
    (N, 3), ``key_error`` (N,) metres, ``unreachable`` (N,) bool, ``clamped`` (N,) bool.
    ``trace`` (or None): the arm stage's per-frame state, with which
    :func:`core.retarget.incremental.retarget_update` redoes only the frames an
    edit can change (see :meth:`.stages.Job.start_trace`).
    """

    clip: Clip
    direct: Clip
    diagnostics: dict = field(default_factory=dict)
    trace: dict | None = None

    def frame_info(self, i: int) -> dict:
        d = self.diagnostics
        out = {"frame": i, "relations": d.get("relations", [[]] * (i + 1))[i] if d.get("relations") else []}
        for side in ("l", "r"):
            a = d.get(side)
            if not a:
                continue
            out[side] = {k: (v[i].tolist() if hasattr(v[i], "tolist") else v[i]) for k, v in a.items()}
        return out


def direct(clip: Clip, target) -> Clip:
    """The paper's "before retargeting" baseline: the same joint angles on ``target``."""
    name = target.name if hasattr(target, "name") else str(target)
    return clip.copy(character=name, provenance={
        "kind": "retargeted", "method": "direct", "from": clip.gloss or clip.path,
        "source": clip.character, "target": name, "parent": clip.provenance})


__all__ = ["RetargetResult", "RetargetSettings", "direct"]
