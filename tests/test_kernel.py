"""The compiled arm-IK kernel gives the numpy reference's results.

Tolerances: candidate outputs within 1e-11 (the same formulas, evaluated in
another floating-point order); whole solves and clips: the same chosen
candidates (hand rotation and swivel within 1e-8 rad) and angles within 1e-8
rad -- a pattern search can amplify a last-bit difference a little, never
into another choice.
"""

import dataclasses
import os
import subprocess
import sys
from contextlib import contextmanager

import numpy as np
import pytest

from core.model.character_builder import Measures, build_character
from core.model.kinematics import forward
from core.model.skeleton import arm_dofs
from core.retarget import RetargetSettings, kernel, retarget_batch
from core.retarget.armik import DELTAS, PSI_GRID, ArmChain, _grid, _Problem, _refine, reference_normals, solve
from core.retarget.guards import Guards, HeadGuard, TorsoGuard

TOL = 1e-8


@contextmanager
def backend(name):
    old = kernel.set_backend(name)
    try:
        yield
    finally:
        kernel.set_backend(old)


def _random_target(rng):
    H = rng.uniform(1.15, 1.95)
    return build_character("Random", Measures(
        stature=H, upper_arm=0.186 * H * rng.uniform(0.8, 1.2), forearm=0.146 * H * rng.uniform(0.8, 1.2),
        hand=0.108 * H * rng.uniform(0.8, 1.3), head_height=0.130 * H * rng.uniform(0.85, 1.35),
        shoulder_width=0.230 * H * rng.uniform(0.85, 1.15)))


def _problems(joe, target, clip, side, rng, n=40):
    """Arm problems of ``n`` frames of a library clip on ``target``: goals moved off the
    direct copy by up to 6 cm, with both guards active everywhere."""
    fr = rng.choice(clip.n_frames, size=min(n, clip.n_frames), replace=False)
    q = clip.dof[fr]
    ch, chs = ArmChain.build(target, side), ArmChain.build(joe, side)
    P, Ps = forward(target, q), forward(joe, q)
    k = 28 if side == "r" else 6          # a fingertip of that hand
    Rw, W = P.rotations[:, ch.wrist], P.positions[:, ch.wrist]
    f = np.einsum("nji,nj->ni", Rw, P.points[:, k] - W)
    goal = P.points[:, k] + rng.uniform(-0.06, 0.06, (fr.size, 3))
    n_ = fr.size
    fh = rng.normal(0, 0.05, (n_, 14, 3))
    head = HeadGuard(fh=fh, centre=goal + rng.normal(0, 0.05, (n_, 3)), R=Ps.rotations[:, 0],
                     radii=np.array([0.08, 0.11, 0.1]), allow=np.full(n_, 0.002), active=np.ones(n_, bool))
    torso = TorsoGuard(fh=fh, origin=goal - [0.0, 0.15, 0.12], R=Ps.rotations[:, 0],
                       centre=np.array([0.0, 0.1, 0.0]), half=np.array([0.18, 0.2, 0.12]),
                       allow_hand=np.full(n_, 0.002), allow_fore=np.full(n_, 0.01), active=np.ones(n_, bool))
    args = (ch, P.positions[:, ch.shoulder], P.rotations[:, ch.parent], f, goal, Ps.rotations[:, chs.wrist],
            reference_normals(chs, Ps, Ps.points[:, k]))
    return args, Guards(head, torso)


@pytest.fixture(scope="module")
def problems(joe, lib):
    rng = np.random.default_rng(3)
    out = []
    for gloss, side in (("MOTHER", "r"), ("CLAP", "l"), ("RECTANGLE", "r")):
        args, g = _problems(joe, _random_target(rng), lib.load(gloss), side, rng)
        out.append((args, g))
    return out


@pytest.mark.cpu_sensitive
def test_candidate_evaluation_matches_numpy(problems):
    rng = np.random.default_rng(0)
    for args, g in problems:
        for guard in (None, g):
            prob = _Problem(*args, (0.8, 0.15, 0.05), guard)
            n = prob.S.shape[0]
            X = np.concatenate([rng.normal(0, 0.8, (n, 50, 3)), rng.uniform(-np.pi, np.pi, (n, 50, 1))], 2)
            X[:, 25:] = _grid(DELTAS[:5], PSI_GRID[:5])[None]        # shared rotations (cached circles)
            psi = np.broadcast_to(PSI_GRID, (n, PSI_GRID.size))
            got = {}
            for b in ("numpy", "numba"):
                with backend(b):
                    p2 = _Problem(*args, (0.8, 0.15, 0.05), guard)
                    got[b] = (p2.evaluate(X), p2.evaluate(X, guarded=False), p2.evaluate_swivels(psi))
            for ra, rb in zip(got["numpy"], got["numba"]):
                for a, b in zip(ra, rb):
                    if hasattr(a, "angles"):
                        for k in ("angles", "E", "W", "violation", "reach_gap"):
                            np.testing.assert_allclose(getattr(b, k), getattr(a, k), rtol=0, atol=1e-11)
                    else:
                        np.testing.assert_allclose(b, a, rtol=0, atol=1e-11)
            if guard is not None:                                    # the guards do cost somewhere
                assert (got["numba"][0][4] < got["numba"][0][1] - 1e-6).any()


@pytest.mark.cpu_sensitive
def test_scores_alone_equal_the_full_rows(problems):
    """The score-only probe (:meth:`_Problem.scores`) gives bit for bit the scores of the
    full rows, for a grid shared by every problem (passed once) and for per-problem
    candidates, guarded or not; on the numpy reference it is the reference's score."""
    rng = np.random.default_rng(4)
    for args, g in problems:
        prob = _Problem(*args, (0.8, 0.15, 0.05), g)
        n = prob.S.shape[0]
        grid = np.broadcast_to(_grid(DELTAS[:7], PSI_GRID), (n, 7 * PSI_GRID.size, 4))
        own = np.concatenate([rng.normal(0, 0.8, (n, 6, 3)), rng.uniform(-np.pi, np.pi, (n, 6, 1))], 2)
        for X in (grid, own, own[:, :, None]):
            for guarded in (True, False):
                full = prob.evaluate(np.array(X), guarded=guarded)[0]
                got = prob.scores(X, guarded=guarded)
                assert got.shape == full.shape and np.array_equal(got, full)
        with backend("numpy"):
            assert np.array_equal(prob.scores(grid), prob.evaluate(grid)[0])


@pytest.mark.cpu_sensitive
def test_group_best_and_swivel_scores_equal_the_full_rows(problems):
    """The pruned per-group best (the ring probe's sector picks) is argmax over the full
    rows' scores within each group, index and score, bit for bit (guarded or not); the
    score-only swivels are the full swivel rows' scores.  On the numpy reference both
    are the reference's own argmax and scores."""
    for args, g in problems:
        prob = _Problem(*args, (0.8, 0.15, 0.05), g)
        n = prob.S.shape[0]
        X = _grid(DELTAS[:13], PSI_GRID)
        groups = (np.arange(X.shape[0]) % PSI_GRID.size) * 3 // PSI_GRID.size
        for guarded in (False, True):
            full = prob.evaluate(np.broadcast_to(X, (n,) + X.shape).copy(), guarded=guarded)[0]
            want = np.stack([np.argmax(np.where(groups[None] == q, full, -np.inf), 1) for q in range(3)], 1)
            idx, sc = prob.group_best(X, groups, 3, guarded=guarded)
            assert np.array_equal(idx, want) and np.array_equal(sc, np.take_along_axis(full, want, 1))
        psi = PSI_GRID[None, :21] + np.linspace(-0.1, 0.1, n)[:, None]
        assert np.array_equal(prob.swivel_scores(psi), prob.evaluate_swivels(psi)[0])
        with backend("numpy"):
            full = prob.evaluate(np.broadcast_to(X, (n,) + X.shape))[0]
            idx, sc = prob.group_best(X, groups, 3)
            assert np.array_equal(sc, np.take_along_axis(full, idx, 1))
            assert np.array_equal(prob.swivel_scores(psi), prob.evaluate_swivels(psi)[0])


@pytest.mark.cpu_sensitive
def test_compiled_track_is_the_compass_search_on_compiled_candidates(problems):
    """The joint-space smoothing's compass search towards target angles, compiled
    (kernel.refine with a target), visits and returns what the shared compass loop
    (armik.compass) returns on the compiled candidate evaluation, bit for bit."""
    from core.retarget.armik import compass
    from core.retarget.continuity import ITERS, LAMBDA, MIN_STEP, STEP0, _scores, track
    rng = np.random.default_rng(2)
    for args, g in problems:
        prob = _Problem(*args, (0.8, 0.15, 0.05), g)
        n = prob.S.shape[0]
        x0 = np.concatenate([rng.normal(0, 0.2, (n, 3)), rng.uniform(-np.pi, np.pi, (n, 1))], 1)
        target = prob.evaluate(x0 + rng.normal(0, 0.1, x0.shape))[3].angles.copy()
        got = track(prob, x0, target)
        want = compass(prob, x0, lambda sub, X, rows: _scores(sub, X, target[rows], LAMBDA), ITERS, STEP0,
                       MIN_STEP)[0]
        assert np.array_equal(got, want)
        assert np.abs(got - x0).max() > 1e-3                          # it did walk


@pytest.mark.cpu_sensitive
def test_coherent_choice_matches_numpy():
    """The compiled choice of the coherent swivel picks numpy's: near-equal scores (ties
    exact and within the tolerance), infeasible frames, known elbows from outside and
    sequence breaks."""
    from core.retarget.armik import NEAR_EQUAL, _coherent_choice
    rng = np.random.default_rng(8)
    N, K = 300, 36
    sc = np.round(rng.uniform(0.95, 1.0, (N, K)), 3)                   # many exact ties
    m = rng.random((N, K)) < 0.3
    sc[m] -= rng.uniform(0.0, 2 * NEAR_EQUAL, int(m.sum()))
    sc[::17] = -5.0                                                    # infeasible frames
    E = rng.normal(0.0, 0.1, (N, K, 3))
    ext = np.full((N, 3), np.nan)
    ext[::11] = rng.normal(0.0, 0.1, (ext[::11].shape[0], 3))
    breaks = rng.random(N) < 0.05
    got = {}
    for b in ("numpy", "numba"):
        with backend(b):
            got[b] = _coherent_choice(None, sc, E, ext, breaks)
    assert np.array_equal(got["numpy"], got["numba"])
    assert (got["numpy"] != np.argmax(sc, 1)).mean() > 0.3             # coherence did choose


@pytest.mark.cpu_sensitive
def test_pattern_search_matches_numpy(problems):
    rng = np.random.default_rng(1)
    for args, g in problems:
        prob = _Problem(*args, (0.8, 0.15, 0.05), g)
        x0 = np.concatenate([rng.normal(0, 0.3, (prob.S.shape[0], 3)),
                             rng.uniform(-np.pi, np.pi, (prob.S.shape[0], 1))], 1)
        res = {}
        for b in ("numpy", "numba"):
            with backend(b):
                res[b] = _refine(_Problem(*args, (0.8, 0.15, 0.05), g), x0, 12)
        np.testing.assert_allclose(res["numba"][0], res["numpy"][0], rtol=0, atol=TOL)
        np.testing.assert_allclose(res["numba"][1], res["numpy"][1], rtol=0, atol=TOL)


@pytest.mark.cpu_sensitive
def test_solve_makes_the_same_choices(problems):
    for args, g in problems:
        for kw in ({}, {"sequential": True}, {"guard": g, "sequential": True}):
            sols = {}
            for b in ("numpy", "numba"):
                with backend(b):
                    sols[b] = solve(*args, **kw)
            a, b = sols["numpy"], sols["numba"]
            np.testing.assert_allclose(b.rotvec, a.rotvec, rtol=0, atol=TOL)
            np.testing.assert_allclose(b.psi, a.psi, rtol=0, atol=TOL)
            np.testing.assert_allclose(b.angles, a.angles, rtol=0, atol=TOL)
            assert (b.clamped == a.clamped).all() and (b.unreachable == a.unreachable).all()


@pytest.mark.parametrize("target", ["Lisa", "Jali", "YuXin", "Susan", "Lili", "random"])
def test_library_retargets_the_same(lib, joe, target):
    """Every fourth clip of the bundled library, whole pipeline: the same arm angles, G
    and flags on every frame.  Finger angles too, but for the rare frame where the
    finger IK (damped least squares near a singular, straight finger) turns a
    last-bit difference of the wrist into another finger pose (HESITATE on Jali,
    frame 40: 0.065 rad with arms equal to 6e-16): at most 0.5 % of the frames."""
    tgt = _random_target(np.random.default_rng(7)) if target == "random" else target
    clips = [c for _, c in lib.clips()][::4]
    arm = np.concatenate([arm_dofs(s)[:7] for s in "lr"])
    res = {}
    for b in ("numpy", "numba"):
        with backend(b):
            res[b] = retarget_batch(clips, joe, tgt, RetargetSettings())
    frames, off = 0, 0
    for ra, rb in zip(res["numpy"], res["numba"]):
        qa, qb = ra.clip.dof, rb.clip.dof
        np.testing.assert_allclose(qb[:, arm], qa[:, arm], rtol=0, atol=TOL, err_msg=ra.clip.gloss)
        frames += qa.shape[0]
        off += int((np.abs(qb - qa).max(1) > TOL).sum())
        for s in "rl":
            da, db = ra.diagnostics[s], rb.diagnostics[s]
            np.testing.assert_allclose(db["G"], da["G"], rtol=0, atol=1e-9, err_msg=ra.clip.gloss)
            for k in ("unreachable", "clamped", "solved"):
                assert (da[k] == db[k]).all(), (ra.clip.gloss, s, k)
    assert off <= 0.005 * frames, (off, frames)


def test_backend_setting():
    assert kernel.backend() in ("numba", "numpy")
    with pytest.raises(ValueError):
        kernel.set_backend("fortran")
    env = dict(os.environ, SIGNRETARGET_KERNEL="numpy")
    r = subprocess.run([sys.executable, "-c", "from core.retarget import kernel; print(kernel.backend())"],
                       env=env, capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "numpy"


_READ_ONLY = """
import os, sys
core = os.path.dirname(os.path.abspath(sys.argv[1]))
real = os.access
def access(path, mode, **kw):   # the package and the home are read-only (also when run as root)
    p = os.path.abspath(path)
    if mode & os.W_OK and (p.startswith(core) or p.startswith(os.environ["HOME"])):
        return False
    return real(path, mode, **kw)
os.access = access
"""


@pytest.mark.parametrize("module, call", [
    ("core.retarget.kernel", "assert m._clip(3.0, 0.0, 2.0) == 2.0"),
    ("core.evaluation.dtw_kernel", "import numpy as np; p = np.zeros(4); m._prefix(np.array([3.0, 1.0, 2.0]), p, p.copy()); "
                                   "assert p[-1] == 6.0"),
])
def test_cache_falls_back_to_a_temporary_folder_on_a_read_only_install(tmp_path, module, call):
    """Where neither the package folders nor the user's cache folder (HOME and
    XDG_CACHE_HOME on a read-only folder) are writable, every compiled module -- the
    engine's and the recognizer's -- still imports, compiles and caches, in a temporary
    folder (one small kernel compiled here)."""
    import core
    home = tmp_path / "home"
    (home / ".cache").mkdir(parents=True)
    code = _READ_ONLY + (f"import importlib; m = importlib.import_module({module!r})\n"
                         f"print(os.environ['NUMBA_CACHE_DIR']); {call}\n")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env.update(TMPDIR=str(tmp_path / "tmp"), HOME=str(home), XDG_CACHE_HOME=str(home / ".cache"))
    (tmp_path / "tmp").mkdir()
    r = subprocess.run([sys.executable, "-c", code, core.__file__], env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().startswith(str(tmp_path / "tmp"))
    assert any((tmp_path / "tmp" / "signretarget-numba").rglob("*.nbi"))
    assert not any(home.rglob("*.nbi"))


@pytest.mark.cpu_sensitive
def test_analysis_pairs_match_numpy_with_ties_and_nan():
    """The compiled two-nearest search of the analysis picks the same pairs as the numpy
    reference, exact ties (points on a grid) and missing points included; whole
    relation tracks are the same bit for bit (one hand length, or one per frame)."""
    from core.model.character import HAND_SET, HEAD_SET
    from core.retarget.analysis import _two_nearest, analyse, relation_weights
    from core.retarget.weights import ARRAY_FIELDS
    rng = np.random.default_rng(5)
    for trial in range(60):
        pts = rng.integers(0, 3, size=(12, 55, 3)).astype(float) * (0.03 if trial % 2 else 1.0)
        pts[rng.random((12, 55)) < (0.97 if trial % 5 == 0 else 0.05)] = np.nan
        for A, B in ((HAND_SET["r"], HAND_SET["l"]), (HAND_SET["l"], HEAD_SET)):
            got = _two_nearest(pts, A, B), kernel.two_nearest(pts, A, B)
            assert np.array_equal(got[0][0], got[1][0])
            assert np.array_equal(got[0][1], got[1][1])
        hl = 0.18 if trial % 3 else rng.uniform(0.1, 0.3, 12)
        with backend("numpy"):
            want = analyse(pts, hl, 0.04, 0.6, 0.3)
        with backend("numba"):
            have = analyse(pts, hl, 0.04, 0.6, 0.3)
        for rel, t in want.items():
            for f in ARRAY_FIELDS:
                assert np.array_equal(getattr(have[rel], f), getattr(t, f)), (rel, f)
        for b in ("numpy", "numba"):
            with backend(b):
                w = relation_weights(pts, hl, 0.6, 0.3)
            assert all(np.array_equal(w[rel], t.weight) for rel, t in want.items()), (b, np.ndim(hl))


@pytest.mark.cpu_sensitive
def test_contact_rows_match_numpy(lib, joe):
    """The compiled close-pair search of the contacts gives numpy's rows, in its order
    (hand-hand, right hand-head and both hands' pinches have rows here)."""
    from core.retarget.contacts import contact_groups, source_contacts
    pts = forward(joe, np.concatenate([lib.load(g).dof for g in ("CLAP", "MOTHER", "SMELL", "HESITATE")])).points
    pts[3, 33] = np.nan
    for pinches in (True, False):
        got = {}
        for b in ("numpy", "numba"):
            with backend(b):
                got[b] = source_contacts(pts, 0.2, 0.25, pinches)
        assert set(contact_groups(got["numpy"])) == ({0, 1, 3, 4} if pinches else {0, 1})
        for f in ("frame", "a", "b", "d"):
            assert np.array_equal(getattr(got["numpy"], f), getattr(got["numba"], f)), f
    # thresholds exactly at a pair's distance and one ulp either side of it (the compiled
    # search skips the square root only where the squared distance is clearly above)
    d = np.linalg.norm(pts[:, 33] - pts[:, 11], axis=-1)
    for thr in (d, np.nextafter(d, 0.0), np.nextafter(d, 1.0)):
        got = {}
        for b in ("numpy", "numba"):
            with backend(b):
                got[b] = source_contacts(pts, thr, 1.0)
        for f in ("frame", "a", "b", "d"):
            assert np.array_equal(getattr(got["numpy"], f), getattr(got["numba"], f)), f


def _numpy_matmul_fuses():
    """Whether numpy's matmul rounds 3 x 3 products and matrix-vector products as the
    compiled FK does (fused multiply-adds, OpenBLAS's order on x86-64)."""
    from core.retarget import kernel_fk
    rng = np.random.default_rng(5)
    A, B, x = rng.normal(size=(200, 3, 3)), rng.normal(size=(200, 3, 3)), rng.normal(size=(200, 3))
    C, y, z = np.empty((3, 3)), np.empty(3), np.zeros(3)
    for a, b, v, c, w in zip(A, B, x, A @ B, (A @ x[..., None])[..., 0]):
        kernel_fk._mm(a, b, C)
        kernel_fk._mv(a, v, z, y)
        if not (np.array_equal(C, c) and np.array_equal(y, w)):
            return False
    return True


@pytest.mark.cpu_sensitive
@pytest.mark.parametrize("name", ["Joe", "Lili", "random"])
def test_compiled_forward_kinematics_matches_numpy(lib, name):
    """The compiled FK gives the numpy reference's rotations, joints and points (user
    points a pin adds included): bit for bit (signs of zeros too) where numpy's matmul
    fuses its multiply-adds as the compiled one does, else within 1e-13; and it is the
    reference itself when that is selected."""
    from core.model.characters import get_character
    from core.retarget import kernel_fk
    ch = _random_target(np.random.default_rng(3)) if name == "random" else get_character(name)
    ch = dataclasses.replace(ch, point_joint=np.r_[ch.point_joint, 7],
                             point_offset=np.r_[ch.point_offset, [[0.01, -0.02, 0.03]]])
    q = np.concatenate([lib.load(g).dof for g in ("CLAP", "MOTHER")])
    q = q + np.random.default_rng(1).normal(0.0, 0.3, q.shape)
    exact = _numpy_matmul_fuses()
    for frames in (q, q[4], q[:0]):
        got, ref = kernel_fk.forward(ch, frames), forward(ch, frames)
        for a in ("rotations", "positions", "points"):
            x, y = getattr(got, a), getattr(ref, a)
            assert x.shape == y.shape
            if exact:
                assert np.array_equal(x, y) and np.array_equal(np.signbit(x), np.signbit(y)), a
            else:
                np.testing.assert_allclose(x, y, rtol=0, atol=1e-13)
    assert kernel_fk.forward(ch, q, joints_only=True).points.shape == (q.shape[0], 0, 3)
    with backend("numpy"):
        assert np.array_equal(kernel_fk.forward(ch, q).points, forward(ch, q).points)


@pytest.mark.cpu_sensitive
@pytest.mark.parametrize("k", [33, 36, 17, 21])
def test_compiled_finger_steps_match_numpy(lib, k):
    """The finger IK on the compiled normal equations (kernel_finger) gives the numpy
    reference's angles and errors: bit for bit where numpy's matmul fuses its
    multiply-adds (as the compiled FK's check), else within TOL (1e-8 rad; measured 3.4e-12
    with OPENBLAS_CORETYPE=Prescott, where the damped least squares amplifies the FK's
    last-bit differences past the 1e-12 this test once asked for); a thumb and a ring
    fingertip, an index pad and the thumb's middle joint (level 2), on random poses and
    goals up to 3 cm away."""
    from core.model.characters import get_character
    from core.retarget.fingerik import point_digit, solve_finger
    ch = get_character("Lili")
    assert point_digit(ch, k) is not None
    rng = np.random.default_rng(k)
    q = lib.load("MOTHER").dof[:30] + rng.normal(0.0, 0.2, (30, 70))
    P = forward(ch, q)
    goal = P.points[:, k] + rng.uniform(-0.03, 0.03, (30, 3))
    got = {}
    for b in ("numpy", "numba"):
        with backend(b):
            got[b] = solve_finger(ch, q, P, k, goal)
    assert np.abs(got["numba"][0] - q).max() > 1e-3              # the fingers did move
    for x, y in zip(got["numba"], got["numpy"]):
        if _numpy_matmul_fuses():
            assert np.array_equal(x, y)
        else:
            np.testing.assert_allclose(x, y, rtol=0, atol=TOL)


@pytest.mark.cpu_sensitive
def test_body_depths_match_numpy():
    """The compiled head and chest depths give the numpy reference's, points outside,
    deep inside and missing (NaN) included."""
    from core.retarget.guards import deepest_in_chest, head_depth, torso_depth, torso_depths
    rng = np.random.default_rng(9)
    N, P = 40, 22
    pts = rng.normal(0.0, 0.12, (N, P, 3))
    pts[3, 5] = np.nan
    origin = rng.normal(0.0, 0.02, (N, 3))
    R = np.linalg.qr(rng.normal(size=(N, 3, 3)))[0]
    radii, centre, half = np.array([0.09, 0.12, 0.1]), np.array([0.0, 0.05, 0.01]), np.array([0.16, 0.2, 0.1])
    got = {}
    for b in ("numpy", "numba"):
        with backend(b):
            got[b] = (head_depth(pts, origin, R, radii), torso_depths(pts, origin, R, centre, half),
                      torso_depth(pts, origin, R, centre, half),
                      *deepest_in_chest(pts, np.arange(4, 15), origin, R, centre, half))
    assert (got["numpy"][0] > 0).sum() > N // 2 and (got["numpy"][1] == 0).any() and (got["numpy"][1] > 0).any()
    for x, y in zip(got["numpy"], got["numba"]):
        np.testing.assert_allclose(y, x, rtol=0, atol=1e-14)
    assert got["numba"][1][3, 5] == 0.0 and np.array_equal(got["numba"][3], got["numpy"][3])
    assert (got["numpy"][3] > 0).any() and got["numpy"][3].max() <= 10
    for b in ("numpy", "numba"):
        with backend(b), pytest.raises(ValueError, match="contiguous"):
            deepest_in_chest(pts, np.array([4, 5, 9]), origin, R, centre, half)


def test_hand_sets_are_contiguous_blocks():
    """The chest guard passes each hand's point set as a block to the compiled scan, which
    reads ``block[0] .. block[-1]``: the sets must be contiguous ranges."""
    from core.model.character import HAND_SET
    for s in "rl":
        assert np.array_equal(HAND_SET[s], np.arange(HAND_SET[s][0], HAND_SET[s][-1] + 1))


def test_warm_up_compiles_the_streaming_kernels_too():
    """The app's start-up warm-up (kernel.warm_up) leaves every compiled function of the
    streaming path ready: the forward kinematics, the finger IK's, the body depths, pairs
    and contacts."""
    from core.retarget import kernel_body, kernel_finger, kernel_fk
    assert kernel.warm_up() >= 0.0
    for f in (kernel_fk._forward, kernel_finger.system, kernel_finger.points, kernel_body.ellipsoid_depths,
              kernel_body.box_depths, kernel_body.deepest_in_box, kernel.relation_pairs, kernel.pair_rows,
              kernel.evaluate):
        assert f.signatures, f
