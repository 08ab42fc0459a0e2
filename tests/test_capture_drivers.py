"""Every driver against its emulator over a real pty (pyserial on /dev/pts/N)."""

import time

import numpy as np
import pytest

from core.capture.cyberglove import CyberGlove
from core.capture.dt5 import DataGlove5
from core.capture.emu_cyberglove import CyberGloveEmulator
from core.capture.emu_dt5 import DataGlove5Emulator
from core.capture.emu_fastrak import FastrakEmulator
from core.capture.emu_flock import FlockEmulator
from core.capture.emulator import Faults
from core.capture.fastrak import Fastrak
from core.capture.flock import Flock
from core.capture.motion import HeldPose, SyntheticMotion
from core.capture.ports import DeviceError
from core.model.transforms import rotvec_from_matrix

POSE = HeldPose(SyntheticMotion().dof_at(1.234))


def stream(driver, n, timeout=10.0):
    driver.start_stream()
    got, end = [], time.monotonic() + timeout
    while len(got) < n and time.monotonic() < end:
        got += driver.read()
    driver.stop_stream()
    assert len(got) >= n, f"only {len(got)} records"
    return got


def read_reply(serial, n, timeout=10.0) -> bytes:
    """``n`` bytes of a reply (the port's own read timeout is 50 ms, shorter than an
    emulator thread may take to answer on a loaded machine)."""
    got, end = b"", time.monotonic() + timeout
    while len(got) < n and time.monotonic() < end:
        got += serial.read(n - len(got))
    return got


def angle_between(R1, R2):
    return float(np.linalg.norm(rotvec_from_matrix(R1.T @ R2)))


# -- CyberGlove -----------------------------------------------------------------------------
@pytest.mark.parametrize("n,status,timestamp,stop", [(22, True, False, "ctrl-c"),
                                                      (18, False, True, "caret-c"),
                                                      (22, True, True, "caret-c")])
def test_cyberglove_poll_stream_and_stop(n, status, timestamp, stop):
    with CyberGloveEmulator(n_sensors=n, side="l", motion=POSE) as emu:
        d = CyberGlove(emu.port, status=status, timestamp=timestamp, stop=stop)
        info = d.open()
        assert info["sensors"] == n and info["right_hand"] is False
        truth = emu.raw_at(0.0)
        r = d.poll()
        np.testing.assert_array_equal(r.raw, truth)
        assert (r.status is not None) == status and (r.timestamp is not None) == timestamp
        recs = stream(d, 10)
        assert all(np.array_equal(x.raw, truth) for x in recs)
        np.testing.assert_array_equal(d.poll().raw, truth)   # the stop form was understood
        assert d.parser.stats.problems == 0
        d.close()


def test_cyberglove_typed_pts_path_and_pyserial_url(tmp_path):
    with CyberGloveEmulator(motion=POSE) as emu:
        for port in (emu.pty.slave_path, f"spy://{emu.pty.slave_path}?file={tmp_path / 'spy.txt'}"):
            d = CyberGlove(port)
            assert d.open()["sensors"] == 22
            np.testing.assert_array_equal(d.poll().raw, emu.raw_at(0.0))
            d.close()
        assert (tmp_path / "spy.txt").stat().st_size > 0


def test_cyberglove_error_replies():
    with CyberGloveEmulator(plugged=False) as emu:
        with pytest.raises(DeviceError, match="not ready"):
            CyberGlove(emu.port).open()
    with CyberGloveEmulator(motion=POSE) as emu:
        d = CyberGlove(emu.port)
        d.open()
        emu.plugged = False
        with pytest.raises(DeviceError, match="glove unplugged"):
            d.poll()
        assert d.parser.stats.device_errors["glove unplugged"] == 1
        d.serial.write(b"Z")                                   # unknown command
        assert read_reply(d.serial, 3) == b"e?\x00"
        d.close()


def test_wrong_baud_rate_is_detected_and_the_right_one_works():
    with CyberGloveEmulator(motion=POSE, faults=Faults(baud=19200)) as emu:
        with pytest.raises(DeviceError, match="baud"):
            CyberGlove(emu.port, baud=115200, reply_timeout=0.2).open()
        d = CyberGlove(emu.port, baud=19200)
        assert d.open()["baud"] == 19200
        np.testing.assert_array_equal(d.poll().raw, emu.raw_at(0.0))
        d.close()


def test_noise_moves_the_values_not_the_framing():
    with CyberGloveEmulator(motion=POSE, faults=Faults(noise_deg=3.0), seed=1) as emu:
        d = CyberGlove(emu.port)
        d.open()
        raw = np.array([r.raw for r in stream(d, 30)], dtype=float)
        truth = emu.F @ np.degrees(POSE.dof)                        # sensor angles, no noise
        angles = emu.calibration.angles(raw)
        assert raw.std(axis=0).mean() > 1.0                         # the readings scatter
        assert abs((angles - truth).mean()) < 1.0                   # around the true hand
        assert d.parser.stats.problems == 0
        d.close()


def test_cyberglove_damaged_stream_is_counted_never_wrong():
    with CyberGloveEmulator(motion=POSE, faults=Faults(garbage=0.3, drop=0.003), seed=3) as emu:
        d = CyberGlove(emu.port)
        d.open()
        recs = stream(d, 40)
        truth = emu.raw_at(0.0)
        assert all(np.array_equal(r.raw, truth) for r in recs)
        st = d.parser.stats
        assert st.problems > 0 and st.resyncs > 0
        d.close()


# -- 5DT Data Glove 5 ------------------------------------------------------------------------
@pytest.mark.parametrize("side,trailer", [("r", None), ("l", 0x55), ("r", 0x40)])
def test_dt5_poll_stream_and_info(side, trailer):
    with DataGlove5Emulator(side=side, trailer=trailer, motion=POSE) as emu:
        d = DataGlove5(emu.port, trailer=trailer is not None, checksum=True)
        info = d.open()
        assert info["right_hand"] == (side == "r") and info["name"] == "DG5 emulator"
        truth = emu.raw_at(0.0)
        assert truth.max() > 0                               # the fingers are curled
        r = d.poll()
        np.testing.assert_array_equal(r.raw, truth)
        pitch, roll = emu.tilt_at(0.0)
        assert r.tilt == pytest.approx((pitch * 180 / 255, roll * 180 / 255))
        assert all(np.array_equal(x.raw, truth) for x in stream(d, 10))
        np.testing.assert_array_equal(d.poll().raw, truth)   # the stream stopped
        assert d.parser.stats.problems == 0
        d.close()
    with DataGlove5Emulator(faults=Faults(wrong_baud=True)) as emu:
        with pytest.raises(DeviceError, match="baud"):
            DataGlove5(emu.port, reply_timeout=0.2).open()


def test_dt5_damaged_stream_with_checksum_is_never_wrong():
    with DataGlove5Emulator(motion=POSE, faults=Faults(garbage=0.3, drop=0.003), seed=2) as emu:
        d = DataGlove5(emu.port, checksum=True)
        d.open()
        recs = stream(d, 40)
        truth = emu.raw_at(0.0)
        assert all(np.array_equal(r.raw, truth) for r in recs)
        assert d.parser.stats.problems > 0
        d.close()


# -- FASTRAK --------------------------------------------------------------------------------
@pytest.mark.parametrize("binary,units,orientation,crlf,stations", [
    (True, "cm", "quaternion", True, 3), (True, "inch", "quaternion", False, 4),
    (False, "cm", "euler", True, 1), (False, "inch", "quaternion", True, 2)])
def test_fastrak_records_match_the_emulated_sensors(binary, units, orientation, crlf, stations):
    with FastrakEmulator(stations=stations, motion=POSE) as emu:
        d = Fastrak(emu.port, binary=binary, units=units, orientation=orientation, crlf=crlf)
        info = d.open()
        assert info["stations"] == list(range(1, stations + 1))
        polled = d.poll()             # answered after the format commands: they are in effect
        truth = emu.poses_at(0.0)     # in the device unit, as configured now
        scale = 0.01 if units == "cm" else 0.0254
        pos_tol = 1e-5 if binary else 0.0051 * scale
        rot_tol = 1e-6 if binary else (2e-4 if orientation == "euler" else 3e-4)
        for recs in (polled, stream(d, 3 * stations)):
            for r in recs:
                p, R = truth[r.station]
                np.testing.assert_allclose(r.position, p * scale, atol=pos_tol)
                assert angle_between(r.rotation, R) < rot_tol
        assert d.parser.stats.problems == 0
        d.close()


def test_fastrak_status_and_station_list_are_checked():
    with FastrakEmulator(stations=2, motion=POSE) as emu:
        d = Fastrak(emu.port)
        d.open()
        assert d.info["system"].startswith("SignRetarget")
        d.serial.write(b"S")
        status = read_reply(d.serial, 55)
        assert len(status) == 55 and status[:3] == b"21S" and status.endswith(b"\r\n")
        d.close()
    with FastrakEmulator(motion=POSE, faults=Faults(wrong_baud=True)) as emu:
        with pytest.raises(DeviceError, match="baud|garbled"):
            Fastrak(emu.port, reply_timeout=0.2).open()


def test_fastrak_damaged_stream_is_counted_never_wrong():
    with FastrakEmulator(motion=POSE, faults=Faults(garbage=0.3, drop=0.002), seed=5) as emu:
        d = Fastrak(emu.port)
        d.open()
        recs = stream(d, 60)
        truth = emu.poses_at(0.0)
        for r in recs:
            p, R = truth[r.station]
            np.testing.assert_allclose(r.position, p * 0.01, atol=1e-5)
            assert angle_between(r.rotation, R) < 1e-6
        assert d.parser.stats.problems > 0 and d.parser.stats.resyncs > 0
        d.close()


# -- Flock of Birds ----------------------------------------------------------------------------
def flock_truth(emu):
    poses = emu.rig.sensor_poses(emu.character, emu.motion.dof_at(0.0))
    return {b: (p[0], R[0]) for b, (p, R) in poses.items()}


@pytest.mark.parametrize("record,birds,conjugate", [("quaternion", 3, False), ("angles", 1, False),
                                                    ("quaternion", 1, True), ("angles", 3, False)])
def test_flock_records_match_the_emulated_birds(record, birds, conjugate):
    with FlockEmulator(birds=birds, motion=POSE, conjugate=conjugate) as emu:
        d = Flock(emu.port, birds=birds, record=record, conjugate=conjugate)
        info = d.open()
        assert info["group"] == (birds > 1) and info["model"] == "6DFOB" and info["rts_reset"] is False
        truth = flock_truth(emu)
        recs = stream(d, 3 * birds)
        assert {r.station for r in recs} == set(range(1, birds + 1))
        for r in recs:
            p, R = truth[r.station]
            np.testing.assert_allclose(r.position, p, atol=4 * 36 / 32768 * 0.0254)
            assert angle_between(r.rotation, R) < 5e-4
        assert d.parser.stats.problems == 0
        d.close()


def test_flock_damaged_stream_is_counted_orientation_never_wrong():
    with FlockEmulator(birds=3, motion=POSE, faults=Faults(garbage=0.3, drop=0.002), seed=9) as emu:
        d = Flock(emu.port, birds=3)
        d.open()
        recs = stream(d, 60)
        truth = flock_truth(emu)
        assert all(angle_between(r.rotation, truth[r.station][1]) < 5e-4 for r in recs)
        assert d.parser.stats.problems > 0
        d.close()
