"""Capture session: reader threads, one clock, live poses, recording to a clip.

One :class:`DeviceReader` per device runs a loop with short read timeouts
(in a plain thread here; the app runs the same loop in a ``QThread`` through
``thread_factory``).  Every record is stamped with ``time.monotonic_ns()`` on
arrival, reconstructed into DOF at once (glove: :mod:`.handmodel`; tracker:
one complete cycle of all stations, :mod:`.armmodel`) and merged into the
live pose, which goes to ``on_pose``.  While recording, each device's samples
are kept on that clock and resampled (linear interpolation) onto a common
``fps`` grid when the take stops.  A read error or ``stall_timeout`` seconds
without data is a disconnect: the reader reports it, keeps what was recorded,
and reopens the port with exponential backoff; the take goes on and the gap
is recorded in the provenance.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass

import numpy as np
import serial

from ..model.clip import Clip, now_iso
from ..model.skeleton import DOF_NAMES, N_DOF
from .armmodel import TrackerCalibration, default_assignment
from .handmodel import GloveCalibration, GloveReconstructor
from .ports import DeviceError
from .stats import combine

READ_ERRORS = (serial.SerialException, OSError, DeviceError)


@dataclass
class LivePose:
    """The merged pose after one device sample.

    ``dof`` (70,) radians; ``device`` ``"glove"`` or ``"tracker"``; ``seq``
    that device's sample count; ``t_ns`` the sample's arrival and
    ``t_done_ns`` the end of reconstruction (``time.monotonic_ns``).
    """

    dof: np.ndarray
    device: str
    seq: int
    t_ns: int
    t_done_ns: int


class DeviceReader:
    """Connect, stream, read; on failure report, close and reconnect with backoff."""

    def __init__(self, role: str, driver, on_records, on_event, stall_timeout: float = 0.5,
                 max_backoff: float = 2.0):
        self.role, self.driver = role, driver
        self.on_records, self.on_event = on_records, on_event
        self.stall_timeout, self.max_backoff = stall_timeout, max_backoff
        self.connected = False
        self.connections = 0
        self.errors = 0
        self._past_stats = []
        self._parser = None

    def connect(self) -> dict:
        """Open and start streaming (raises DeviceError)."""
        if self._parser is not None:
            self._past_stats.append(self._parser.stats)
        info = self.driver.open()
        self._parser = self.driver.parser
        self.driver.start_stream()
        self.connected = True
        self.connections += 1
        return info

    def stats(self):
        cur = [self._parser.stats] if self._parser is not None else []
        return combine(self._past_stats + cur)

    def run(self, halt: threading.Event) -> None:
        backoff, attempts = 0.1, 0
        last = time.monotonic()
        while not halt.is_set():
            if not self.connected:
                try:
                    info = self.connect()
                except READ_ERRORS as e:
                    attempts += 1
                    if attempts == 1 or attempts % 10 == 0:
                        self.on_event(self.role, "retrying", f"reconnect attempt {attempts} failed: {e}")
                    halt.wait(backoff)
                    backoff = min(2 * backoff, self.max_backoff)
                    continue
                self.on_event(self.role, "reconnected", f"{info.get('device')} on {info.get('port')} "
                                                      f"after {attempts + 1} attempt(s)")
                backoff, attempts, last = 0.1, 0, time.monotonic()
            try:
                recs = self.driver.read()
            except READ_ERRORS as e:
                self._lost(f"read failed: {str(e).splitlines()[0] if str(e) else type(e).__name__}")
                continue
            now = time.monotonic()
            if recs:
                last = now
                try:
                    self.on_records(recs)
                except Exception as e:  # noqa: BLE001 - a bad sample or callback must not end the reader
                    self.errors += 1
                    if self.errors == 1 or self.errors % 100 == 0:
                        self.on_event(self.role, "error", f"sample dropped ({self.errors} so far): "
                                                          f"{type(e).__name__}: {e}")
            elif now - last > self.stall_timeout:
                self._lost(f"no data for {self.stall_timeout:g} s")
        self.driver.close()
        self.connected = False

    def _lost(self, why: str) -> None:
        self.on_event(self.role, "disconnected", why)
        self.driver.close()
        self.connected = False


class CaptureSession:
    """Glove and/or tracker streaming into one live pose and into recorded takes.

    Parameters
    ----------
    glove, tracker : driver or None
        Unopened drivers (:mod:`.devices`).
    side : {"l", "r"} or None
        The captured arm; None takes it from the glove (``?R``), else ``"r"``.
    glove_calibration : GloveCalibration, optional
    tracker_calibration : TrackerCalibration, optional
        Default: stations in order on upper arm, forearm, hand (, chest); not
        aligned until :meth:`calibrate_rest`.
    fps : float
        Frame rate of recorded takes.
    on_pose : callable(LivePose), optional
        Called from the reader threads after every sample; keep it short.
    on_event : callable(dict), optional
        Connection events: ``{"t_s", "device", "kind", "message"}``.
    thread_factory : callable(target, name) -> thread-like, optional
        Object with ``start()`` and ``join(timeout)`` running ``target()``.
    """

    def __init__(self, glove=None, tracker=None, side: str | None = None,
                 glove_calibration: GloveCalibration | None = None,
                 tracker_calibration: TrackerCalibration | None = None, fps: float = 100.0,
                 on_pose=None, on_event=None, thread_factory=None, stall_timeout: float = 0.5):
        if glove is None and tracker is None:
            raise ValueError("a capture session needs a glove, a tracker or both")
        if not (np.isfinite(fps) and fps > 0):
            raise ValueError("fps must be a positive number")
        self.side, self.fps = side, float(fps)
        self.glove_calibration, self.tracker_calibration = glove_calibration, tracker_calibration
        self.on_pose, self.on_event = on_pose, on_event
        self.thread_factory = thread_factory or (lambda target, name: threading.Thread(
            target=target, name=name, daemon=True))
        self.readers: dict[str, DeviceReader] = {}
        for role, drv in (("glove", glove), ("tracker", tracker)):
            if drv is not None:
                self.readers[role] = DeviceReader(role, drv, getattr(self, f"_on_{role}"),
                                                  self._event, stall_timeout)
        self.events: list[dict] = []
        self.infos: dict[str, dict] = {}
        self.current = np.zeros(N_DOF)
        self.seq = {"glove": 0, "tracker": 0}
        self._lock = threading.RLock()
        self._halt = threading.Event()
        self._threads = []
        self._t0 = time.monotonic_ns()
        self._rec: dict | None = None
        self._last: dict[str, tuple] = {}
        self._rest: dict | None = None
        self._cycle: dict[int, np.ndarray] = {}
        self.started_iso = ""
        self.last_take_t0_ns = 0

    # -- lifecycle ------------------------------------------------------------------------
    def start(self) -> None:
        """Open every device (DeviceError if one cannot be opened), then start the readers."""
        self.open()
        self.start_readers()

    def open(self) -> None:
        """Open and configure every device; closes them all and raises DeviceError on failure.

        May block for a few seconds on a silent device: a GUI calls it from a
        worker thread and :meth:`start_readers` from its own.
        """
        try:
            for role, r in self.readers.items():
                self.infos[role] = r.connect()
                self._event(role, "connected",
                            f"{self.infos[role].get('device')} on {self.infos[role].get('port')}")
            self._configure()
        except BaseException:
            for r in self.readers.values():
                r.driver.close()
            raise
        self.started_iso = now_iso()

    def start_readers(self) -> None:
        """Start one reader thread per opened device (after :meth:`open`)."""
        for role, r in self.readers.items():
            t = self.thread_factory(lambda r=r: r.run(self._halt), f"capture-{role}")
            self._threads.append(t)
            t.start()

    def stop(self) -> None:
        """Stop the readers and close the ports (a running take is kept: call stop_recording)."""
        self._halt.set()
        for t in self._threads:
            t.join(2.0)
        self._threads = []
        for r in self.readers.values():   # also when the readers never started
            r.driver.close()

    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc):
        self.stop()

    def _configure(self) -> None:
        g = self.infos.get("glove")
        if self.side is None:
            self.side = "r" if (g is None or g.get("right_hand", True)) else "l"
        tr = self.infos.get("tracker")
        if tr is not None and self.tracker_calibration is None:
            self.tracker_calibration = TrackerCalibration(default_assignment(tr["stations"], self.side))
        if tr is not None:
            missing = [s for s in self.tracker_calibration.assignment if s not in tr["stations"]]
            if missing:
                raise DeviceError(f"tracker calibration uses station(s) {missing}, "
                                  f"the tracker has {tr['stations']}")
        if g is not None:
            n = g["sensors"]
            cal = self.glove_calibration
            if cal is None:
                cal = self.glove_calibration = GloveCalibration(n, side=self.side)
            if cal.n_sensors != n:
                raise DeviceError(f"the glove calibration is for {cal.n_sensors} sensors, "
                                  f"the glove has {n}")
            if cal.side != self.side:
                hands = {"l": "left", "r": "right"}
                raise DeviceError(f"the glove calibration is for the {hands[cal.side]} hand, "
                                  f"the capture is of the {hands[self.side]} hand")
            wrist_by_tracker = tr is not None and any(
                j.endswith("_wrist") for j in self.tracker_calibration.assignment.values())
            self.glove_model = GloveReconstructor(cal, self.side, wrist=not wrist_by_tracker)
            self._glove_idx = self.glove_model.indices
        if tr is not None:
            self._tracker_idx = self.tracker_calibration.dof_indices()
            self._stations = set(self.tracker_calibration.assignment)

    def _event(self, device: str, kind: str, message: str) -> None:
        ev = {"t_s": round((time.monotonic_ns() - self._t0) / 1e9, 4), "device": device,
              "kind": kind, "message": message}
        with self._lock:
            self.events.append(ev)
            if self._rec is not None:
                self._rec["events"].append(ev)
        if self.on_event:
            self.on_event(ev)

    # -- samples ----------------------------------------------------------------------------
    def _on_glove(self, recs) -> None:
        for r in recs:
            self._sample("glove", self._glove_idx, self.glove_model(r.raw), r.t_ns)

    def _on_tracker(self, recs) -> None:
        for r in recs:
            if r.station not in self._stations:
                continue
            if r.station in self._cycle:  # a record of the cycle was lost: start over
                self._cycle = {}
            R = r.rotation
            self._cycle[r.station] = R
            if self._rest is not None:
                self._rest.setdefault(r.station, []).append(R)
            if len(self._cycle) < len(self._stations):
                continue
            cycle, self._cycle = self._cycle, {}
            cal = self.tracker_calibration
            if not cal.aligned:
                continue
            d = cal.reconstruct(cycle)
            vals = np.array([d.get(i, 0.0) for i in self._tracker_idx])
            self._sample("tracker", self._tracker_idx, vals, r.t_ns)

    def _sample(self, role: str, idx, vals: np.ndarray, t_ns: int) -> None:
        with self._lock:
            self.current[idx] = vals
            self.seq[role] += 1
            self._last[role] = (t_ns, vals)
            if self._rec is not None:
                self._rec[role].append((t_ns, vals))
            pose = LivePose(self.current.copy(), role, self.seq[role], t_ns, time.monotonic_ns())
        if self.on_pose:
            self.on_pose(pose)

    # -- calibration --------------------------------------------------------------------------
    def calibrate_rest(self, seconds: float = 0.5) -> TrackerCalibration:
        """Align the tracker from ``seconds`` of samples with the performer in the rest pose."""
        self.begin_rest()
        self._halt.wait(seconds)
        return self.finish_rest()

    def begin_rest(self) -> None:
        """Start collecting rest-pose tracker samples (non-blocking form, for GUIs)."""
        if "tracker" not in self.readers:
            raise DeviceError("no tracker to align")
        with self._lock:
            self._rest = {}

    def finish_rest(self) -> TrackerCalibration:
        """Align from the samples collected since :meth:`begin_rest` (DeviceError if none)."""
        with self._lock:
            samples, self._rest = self._rest or {}, None
        try:
            self.tracker_calibration.align_rest(samples)
        except ValueError as e:
            raise DeviceError(f"tracker alignment failed: {e}") from None
        self._event("tracker", "aligned", f"rest pose from {sum(map(len, samples.values()))} samples")
        return self.tracker_calibration

    def glove_samples(self, seconds: float) -> np.ndarray:
        """Raw glove records over ``seconds`` (k, n_sensors), for the guided calibration.

        Blocks for ``seconds``; the records still go to the live pose as well.
        """
        got = []
        reader = self.readers["glove"]
        old = reader.on_records

        def grab(recs):
            got.extend(r.raw for r in recs)
            old(recs)
        reader.on_records = grab
        self._halt.wait(seconds)
        reader.on_records = old
        return np.array(got, dtype=np.float64).reshape(-1, self.infos["glove"]["sensors"])

    # -- recording ------------------------------------------------------------------------------
    @property
    def recording(self) -> bool:
        return self._rec is not None

    def start_recording(self) -> None:
        with self._lock:
            self._rec = {"t0": time.monotonic_ns(), "started": now_iso(), "events": [],
                         "glove": [], "tracker": []}
            for role, last in self._last.items():
                self._rec[role].append(last)

    def stop_recording(self, gloss: str = "", meaning: str = "") -> Clip:
        """End the take and return it as a clip on the common frame grid."""
        with self._lock:
            rec, self._rec = self._rec, None
        if rec is None:
            raise DeviceError("not recording")
        t0, t1 = rec["t0"], time.monotonic_ns()
        self.last_take_t0_ns = t0
        n = int(np.floor((t1 - t0) / 1e9 * self.fps)) + 1
        grid = t0 + np.arange(n) * (1e9 / self.fps)
        dof = np.zeros((n, N_DOF))
        gaps, counts = {}, {}
        for role in self.readers:
            samples = [s for s in rec[role]]
            counts[role] = sum(1 for t, _ in samples if t >= t0)
            if not samples:
                gaps[role] = [[0.0, round((t1 - t0) / 1e9, 4)]]
                continue
            ts = np.array([t for t, _ in samples], dtype=np.float64)
            vs = np.array([v for _, v in samples])
            idx = self._glove_idx if role == "glove" else self._tracker_idx
            for c, i in enumerate(idx):
                dof[:, i] = np.interp(grid, ts, vs[:, c])
            edges = np.concatenate([ts, [float(t1)]])
            dt = np.diff(edges)
            g = np.nonzero(dt > max(0.1, 5.0 / self.fps) * 1e9)[0]
            gaps[role] = [[round(float(edges[k] - t0) / 1e9, 4), round(float(edges[k + 1] - t0) / 1e9, 4)]
                          for k in g]
        measured = sorted(set(getattr(self, "_glove_idx", [])) | set(getattr(self, "_tracker_idx", [])))
        prov = {
            "kind": "captured", "started": rec["started"], "fps": self.fps,
            "duration_s": round((t1 - t0) / 1e9, 4), "side": self.side,
            "clock": "time.monotonic_ns at record arrival; linear interpolation onto the fps grid",
            "devices": {role: self.infos.get(role, {}) for role in self.readers},
            "calibration": {
                "glove": self.glove_calibration.to_dict() if self.glove_calibration else None,
                "tracker": self.tracker_calibration.to_dict() if self.tracker_calibration else None},
            "stats": {role: r.stats().to_dict() for role, r in self.readers.items()},
            "samples": counts, "gaps_s": gaps, "events": rec["events"],
            "measured_dof": [DOF_NAMES[i] for i in measured],
        }
        return Clip(dof=dof, fps=self.fps, gloss=gloss, meaning=meaning, character="Joe",
                    provenance=prov)

    def stats(self) -> dict:
        """Per-device stream statistics (all connections together)."""
        return {role: r.stats() for role, r in self.readers.items()}
