"""Capture sessions against the emulators: round trip of a library clip, disconnects, the CLI."""

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from core.capture.armmodel import TrackerCalibration, default_assignment
from core.capture.cyberglove import CyberGlove
from core.capture.emu_cyberglove import CyberGloveEmulator
from core.capture.emu_fastrak import FastrakEmulator
from core.capture.emu_flock import FlockEmulator
from core.capture.emulator import Faults
from core.capture.fastrak import Fastrak
from core.capture.flock import Flock
from core.capture.handmodel import GloveCalibration, GloveReconstructor
from core.capture.motion import ClipMotion, HeldPose, SyntheticMotion
from core.capture.session import CaptureSession
from core.cli import main
from core.model.clip import Clip, load_clip
from core.model.kinematics import local_rotations
from core.io.resources import library_dir
from core.model.skeleton import DOF_NAMES, JOINT_INDEX, N_DOF
from core.model.transforms import rotvec_from_matrix

ROOT = Path(__file__).resolve().parents[1]
ARM_JOINTS = ("r_shoulder", "r_elbow", "r_wrist")


def wait_for(cond, seconds=10.0) -> bool:
    """Poll ``cond`` until it holds (the reader threads may start late on a loaded machine)."""
    t_end = time.monotonic() + seconds
    while not cond() and time.monotonic() < t_end:
        time.sleep(0.01)
    return cond()


def library_clip(name="father"):
    return load_clip(library_dir() / f"{name}.sgclip")


def joint_errors(q_a, q_b):
    """Rotation angle (rad) between the local rotations of the arm joints, per joint."""
    La, Lb = local_rotations(q_a[None])[0], local_rotations(q_b[None])[0]
    return {j: float(np.linalg.norm(rotvec_from_matrix(La[JOINT_INDEX[j]].T @ Lb[JOINT_INDEX[j]])))
            for j in ARM_JOINTS}


@pytest.fixture
def rig(request, tmp_path):
    """A glove and a tracker emulator sharing one performance clock."""
    tracker = getattr(request, "param", "fastrak")
    motion = HeldPose(np.zeros(N_DOF))
    epoch = time.monotonic()
    g = CyberGloveEmulator(motion=motion, epoch=epoch, link=str(tmp_path / "glove"), log_writes=True)
    E = FastrakEmulator if tracker == "fastrak" else FlockEmulator
    t = E(motion=motion, epoch=epoch, link=str(tmp_path / "tracker"), log_writes=True)
    g.start()
    t.start()
    yield g, t, tracker
    g.stop()
    t.stop()


def tracker_driver(kind, port, **kw):
    return Fastrak(port, **kw) if kind == "fastrak" else Flock(port, birds=3, **kw)


@pytest.mark.parametrize("rig", ["fastrak", "flock"], indirect=True)
def test_every_frame_of_a_library_clip_comes_back_within_device_resolution(rig):
    """Emulator -> pty -> driver -> reconstruction, frame by frame (poll mode)."""
    g_emu, t_emu, kind = rig
    clip = library_clip()
    glove, tracker = CyberGlove(g_emu.port), tracker_driver(kind, t_emu.port)
    glove.open()
    info = tracker.open()
    cal = TrackerCalibration(default_assignment(info["stations"], "r"))
    hand = GloveReconstructor(GloveCalibration(22, side="r"), "r", wrist=False)

    def tracker_sample():
        if kind == "fastrak":
            return {r.station: r.rotation for r in tracker.poll()}
        tracker.start_stream()
        got = {}
        while len(got) < 3:
            got.update({r.station: r.rotation for r in tracker.read()})
        tracker.stop_stream()
        return got

    cal.align_rest(tracker_sample())                       # performer at rest
    tol_hand = hand.tolerance() + 1e-9
    tol_arm = {"fastrak": 1e-5, "flock": 1e-3}[kind]         # float32 / 14-bit quaternion
    worst = 0.0
    for q in clip.dof:
        g_emu.motion = t_emu.motion = HeldPose(q)
        got = np.zeros(N_DOF)
        got[hand.indices] = hand(glove.poll().raw)
        for i, v in cal.reconstruct(tracker_sample()).items():
            got[i] = v
        np.testing.assert_array_less(np.abs(got[hand.indices] - q[hand.indices]), tol_hand)
        errs = joint_errors(got, q)
        worst = max(worst, *errs.values())
        assert max(errs.values()) < tol_arm, errs
    glove.close()
    tracker.close()
    assert glove.parser.stats.problems == 0 and tracker.parser.stats.problems == 0


def test_streamed_take_of_a_library_clip_matches_it(rig):
    """The session's synchronised, resampled take shows each clip frame while it is held."""
    g_emu, t_emu, _ = rig
    lib = library_clip()
    hold = 0.15
    frames = lib.dof[:: max(1, lib.n_frames // 12)][:12]
    clip = Clip(dof=frames, fps=1.0 / hold)
    lead = 0.6
    motion = ClipMotion(clip, lead=lead, loop=False)
    session = CaptureSession(CyberGlove(g_emu.port), Fastrak(t_emu.port), fps=100.0)
    session.start()
    epoch = g_emu.epoch
    g_emu.motion = t_emu.motion = motion
    try:
        time.sleep(max(0.0, epoch + 0.15 - time.monotonic()))
        session.calibrate_rest(0.3)
        time.sleep(max(0.0, epoch + lead - time.monotonic()))
        session.start_recording()
        time.sleep(lead + hold * len(frames) + epoch - time.monotonic())
        take = session.stop_recording(gloss="FATHER")
    finally:
        session.stop()
    assert take.provenance["kind"] == "captured"
    # no outage (a starved reader on a loaded machine may leave a short gap of ~0.1 s)
    assert all(b - a < 0.3 for gaps in take.provenance["gaps_s"].values() for a, b in gaps)
    hand = session.glove_model
    tol_hand = hand.tolerance() + 1e-9
    t = (session.last_take_t0_ns / 1e9 - epoch) + np.arange(take.n_frames) / take.fps - lead
    checked = matched = 0
    for k, tk in enumerate(t):
        i, phase = int(tk // hold), tk % hold
        if not (0 <= i < len(frames)) or not (0.04 <= phase <= 0.13):
            continue
        checked += 1
        q, got = frames[i], take.dof[k]
        ok_hand = np.all(np.abs(got[hand.indices] - q[hand.indices]) < tol_hand)
        ok_arm = max(joint_errors(got, q).values()) < 1e-5
        matched += ok_hand and ok_arm
    assert checked > 60
    assert matched >= 0.9 * checked, f"{matched} of {checked} held frames matched"


def test_disconnects_mid_take_keep_every_frame_and_reconnect(rig):
    g_emu, t_emu, _ = rig
    g_emu.motion = t_emu.motion = SyntheticMotion(lead=0.0, speed=0.5)
    events = []
    session = CaptureSession(CyberGlove(g_emu.port), Fastrak(t_emu.port), stall_timeout=0.25,
                             on_event=events.append)
    session.start()
    try:
        session.calibrate_rest(0.2)   # the rest alignment is off here: only continuity matters
        session.start_recording()
        time.sleep(0.4)
        g_emu.disconnect(0.4, "reopen")          # hang up; a new pty behind the same link
        time.sleep(0.2)
        t_emu.disconnect(0.4, "silent")          # stops answering, comes back reset
        time.sleep(1.4)
        take = session.stop_recording()
    finally:
        session.stop()
    kinds = [(e["device"], e["kind"]) for e in events]
    for dev in ("glove", "tracker"):
        assert (dev, "disconnected") in kinds and (dev, "reconnected") in kinds, kinds
    prov = take.provenance
    assert abs(take.n_frames - 1 - 100 * prov["duration_s"]) <= 1    # a continuous frame grid
    # each device dropped and came back; on a loaded machine a late record can make the
    # stall watchdog see one more drop, but every drop is followed by its reconnection
    for dev in ("glove", "tracker"):
        dev_kinds = [e["kind"] for e in prov["events"] if e.get("device") == dev]
        assert dev_kinds.count("reconnected") >= 1, prov["events"]
        assert dev_kinds.count("reconnected") == dev_kinds.count("disconnected"), prov["events"]
    t0, t1 = session.last_take_t0_ns, t0_plus(session.last_take_t0_ns, prov["duration_s"])
    for role, emu in (("glove", g_emu), ("tracker", t_emu)):
        written = sum(1 for w in emu.write_log if t0 <= w <= t1 - 20_000_000)
        # everything written reached the take, but for records still in the line when it
        # dropped (the reader may lag a few records behind on a loaded machine)
        assert prov["samples"][role] >= written - 5, (role, prov["samples"][role], written)
        longest = max(b - a for a, b in prov["gaps_s"][role])
        assert 0.3 <= longest <= 1.5, prov["gaps_s"][role]
    assert np.all(np.isfinite(take.dof))


def t0_plus(t0_ns, seconds):
    return t0_ns + int(seconds * 1e9)


def test_live_pose_callback_gets_both_devices(rig):
    g_emu, t_emu, _ = rig
    poses = []
    with CaptureSession(CyberGlove(g_emu.port), Fastrak(t_emu.port), on_pose=poses.append) as s:
        s.calibrate_rest(0.15)
        assert wait_for(lambda: {p.device for p in poses} == {"glove", "tracker"})
    devices = {p.device for p in poses}
    assert devices == {"glove", "tracker"}
    assert all(p.t_done_ns >= p.t_ns and p.dof.shape == (N_DOF,) for p in poses)


@pytest.mark.parametrize("rig", ["flock"], indirect=True)
def test_cli_capture_against_emulators_in_process(rig, tmp_path, capsys):
    g_emu, t_emu, _ = rig
    g_emu.motion = t_emu.motion = SyntheticMotion(lead=0.5)
    out = tmp_path / "take.sgclip"
    rc = main(["capture", "--glove", f"cyberglove:{g_emu.pty.slave_path}",
               "--tracker", f"flock:{t_emu.port}", "--duration", "0.5", "--rest", "0.3",
               "--gloss", "TEST", "-o", str(out)])
    assert rc == 0
    take = load_clip(out)
    prov = take.provenance
    # 0.5 s asked: a loaded machine may stop the take late, but its grid is its duration
    assert take.gloss == "TEST" and 0.5 <= prov["duration_s"] < 5.0
    assert abs(take.n_frames - 1 - 100 * prov["duration_s"]) <= 1
    assert prov["devices"]["tracker"]["device"] == "flock"
    assert prov["calibration"]["tracker"]["mounting"] and prov["calibration"]["glove"]["n_sensors"] == 22
    assert "r_index2_flexion" in prov["measured_dof"]
    # the saved alignment is reused: no rest pose needed
    rc = main(["capture", "--glove", f"cyberglove:{g_emu.port}", "--tracker", f"flock:{t_emu.port}",
               "--tracker-calibration", str(out), "--duration", "0.2", "--quiet",
               "-o", str(tmp_path / "again.sgclip")])
    assert rc == 0 and load_clip(tmp_path / "again.sgclip").n_frames >= 15
    capsys.readouterr()
    rc = main(["capture", "--glove", f"cyberglove:{tmp_path / 'nothing'}", "-o", str(tmp_path / "x.sgclip")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and err.count("\n") == 0 and "cannot open serial port" in err
    assert not (tmp_path / "x.sgclip").exists()
    assert main(["capture", "--glove", "dataglove:/dev/null", "-o", str(tmp_path / "y")]) == 2


def test_cli_capture_with_a_5dt_glove(tmp_path):
    from core.capture.emu_dt5 import DataGlove5Emulator
    from core.capture.handmodel import reference_pose_dof
    fist = reference_pose_dof("fist", "r")
    with DataGlove5Emulator(motion=HeldPose(fist)) as emu:
        out = tmp_path / "dt5.sgclip"
        assert main(["capture", "--glove", f"5dt:{emu.port}", "--duration", "0.3", "--quiet",
                     "-o", str(out)]) == 0
    take = load_clip(out)
    assert take.provenance["devices"]["glove"]["device"] == "5dt"
    i = DOF_NAMES.index("r_middle2_flexion")
    assert np.degrees(take.dof[-1, i]) == pytest.approx(100.0, abs=1.0)


def test_cli_emulate_prints_a_port_that_a_driver_can_open(tmp_path):
    link = tmp_path / "fastrak"
    proc = subprocess.Popen([sys.executable, "-m", "core", "emulate", "fastrak", "--stations", "2",
                             "--duration", "5", "--link", str(link)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        port = proc.stdout.readline().strip()
        assert port == str(link)
        d = Fastrak(port)
        assert d.open()["stations"] == [1, 2]
        assert len(d.poll()) == 2
        d.close()
    finally:
        proc.terminate()
        proc.wait(10)
    assert not link.exists()


def test_cli_guided_glove_calibration_recovers_the_emulated_performer(tmp_path):
    from core.capture.handmodel import REFERENCE_POSES, load_glove_calibration, reference_pose_dof
    rng = np.random.default_rng(11)
    default = GloveCalibration(22, side="r")
    truth = GloveCalibration(22, gain=default.gain * rng.uniform(1.0, 1.2, 22),
                             offset=default.offset - rng.uniform(0, 6, 22), side="r")
    seconds = 0.5
    poses = Clip(dof=np.stack([reference_pose_dof(n, "r") for n, _, _ in REFERENCE_POSES]),
                 fps=1.0 / seconds)
    with CyberGloveEmulator(calibration=truth, motion=ClipMotion(poses, loop=False)) as emu:
        out = tmp_path / "ana.r.glove.json"
        rc = main(["capture", "--glove", f"cyberglove:{emu.port}", "--calibrate-glove", str(out),
                   "--performer", "Ana", "--pose-seconds", str(seconds), "--no-prompt", "--quiet"])
    assert rc == 0
    fit = load_glove_calibration(out)
    assert fit.performer == "Ana" and fit.side == "r"
    raw = np.arange(1, 255, 11)[:, None].repeat(22, axis=1)
    err = np.abs(fit.angles(raw) - truth.angles(raw))
    err[:, 19] = 0                                   # the palm arch has no reference pose
    assert err.max() < 1.5, err.max(axis=0)


def test_a_failing_pose_callback_is_reported_and_capture_goes_on(rig):
    g_emu, t_emu, _ = rig
    events, calls = [], []

    def bad(pose):
        calls.append(pose)
        raise RuntimeError("viewer crashed")
    with CaptureSession(CyberGlove(g_emu.port), on_pose=bad, on_event=events.append) as s:
        assert wait_for(lambda: len(calls) > 10 and s.stats()["glove"].records > 10)
    assert len(calls) > 10 and s.stats()["glove"].records > 10
    errors = [e for e in events if e["kind"] == "error"]
    assert errors and "viewer crashed" in errors[0]["message"]


def test_live_retargeting_takes_the_newest_pose_for_every_target():
    from core.capture.live import LiveRetarget
    from core.capture.session import LivePose
    results = []
    live = LiveRetarget(["Joe", "Lisa"], lambda t, pose, q, t_done: results.append((t, pose.seq, q)))
    live.start()
    motion = SyntheticMotion()
    try:
        for k in range(1, 31):
            live.offer(LivePose(motion.dof_at(0.05 * k), "glove", k, 0, 0))
            time.sleep(0.002)
        deadline = time.monotonic() + 60      # the first poses may wait for the engine to compile
        while time.monotonic() < deadline and not any(s == 30 for _, s, _ in results):
            time.sleep(0.02)
    finally:
        live.stop()
    assert live.engine.startswith("core.retarget")
    assert {t for t, _, _ in results} == {"Joe", "Lisa"}
    assert any(s == 30 for _, s, _ in results)          # the newest pose is always reached
    assert live.done <= live.offered == 30
    for t, s, q in results:
        assert q.shape == (N_DOF,) and np.all(np.isfinite(q))
        if t == "Joe":                                     # onto the source: unchanged
            np.testing.assert_allclose(q, motion.dof_at(0.05 * s), atol=1e-6)


def test_a_calibration_for_the_other_hand_is_refused(rig):
    from core.capture.ports import DeviceError
    g_emu, _, _ = rig
    s = CaptureSession(CyberGlove(g_emu.port), glove_calibration=GloveCalibration(22, side="l"))
    with pytest.raises(DeviceError, match="left hand"):
        s.start()
    assert s.readers["glove"].driver.serial is None        # the port was closed again


@pytest.mark.parametrize("argv,message", [
    (["emulate", "cyberglove", "--drop", "2"], "probability"),
    (["emulate", "fastrak", "--clip", "no-such.sgclip"], "no-such.sgclip"),
    (["emulate", "fastrak", "--stations", "7"], "1..4 stations"),
    (["capture", "--glove", "cyberglove:/dev/null", "--duration", "0", "-o", "x.sgclip"], "positive"),
    (["capture", "--tracker", "fastrak:/dev/null"], "-o TAKE.sgclip"),
    (["capture", "--tracker", "fastrak:/dev/null", "--stations", "1=knee", "-o", "x"], "segment"),
])
def test_command_line_mistakes_are_one_line_errors(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and message in err, err


@pytest.mark.parametrize("mode", ["reopen", "silent"])
def test_scheduled_disconnect_fault_is_survived(mode, tmp_path):
    faults = Faults(disconnect_at=0.3, disconnect_for=0.3, disconnect_mode=mode)
    events = []
    with CyberGloveEmulator(faults=faults, link=str(tmp_path / "glove")) as emu:
        with CaptureSession(CyberGlove(emu.port), stall_timeout=0.2, on_event=events.append) as s:
            assert wait_for(lambda: any(e["kind"] == "reconnected" for e in events), 20.0)
            n = s.seq["glove"]
            assert wait_for(lambda: s.seq["glove"] > n)     # records flow again
    assert emu.disconnects == 1
    kinds = [e["kind"] for e in events]
    assert kinds[:2] == ["connected", "disconnected"] and "reconnected" in kinds
