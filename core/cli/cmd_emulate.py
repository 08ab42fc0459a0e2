"""signretarget emulate: run a device emulator on a pseudo terminal.

Prints the port to open on the first line of standard output (a stable
symlink with ``--link``, else the ``/dev/pts/N`` path) and runs until Ctrl-C
or ``--duration``.  Output stops when the capture side sends the stop command,
as on the real device.
"""

from __future__ import annotations

import signal
import sys
import time

from ..errors import SignRetargetError

DEVICES = ("cyberglove", "5dt", "fastrak", "flock")


def register(sub):
    p = sub.add_parser("emulate", help="emulate a data glove or tracker on a pseudo terminal",
                       description="Start a CyberGlove, 5DT Data Glove 5, FASTRAK or Flock of Birds emulator that "
                                   "speaks the device's serial protocol on a pty, driven by a clip "
                                   "or a synthetic motion, and print its port.")
    p.add_argument("device", choices=DEVICES)
    p.add_argument("--clip", metavar="FILE", help="play this .sgclip (looped) instead of synthetic motion")
    p.add_argument("--no-loop", action="store_true", help="hold the clip's last frame instead of looping")
    p.add_argument("--lead", type=float, default=1.0, metavar="S",
                   help="seconds of rest pose before the motion (for the tracker alignment; default 1)")
    p.add_argument("--rate", type=float, default=100.0, metavar="HZ", help="stream rate (default 100)")
    p.add_argument("--hand", choices=["l", "r"], default="r", help="which arm and hand (default r)")
    p.add_argument("--sensors", type=int, choices=[18, 22], default=22, help="CyberGlove sensors")
    p.add_argument("--trailer", action="store_true", help="5DT: append the tenth byte 0x55 to packets")
    p.add_argument("--stations", type=int, default=3, metavar="N",
                   help="tracker sensors: upper arm, forearm, hand, chest (default 3)")
    p.add_argument("--noise", type=float, default=0.0, metavar="DEG", help="angle noise (sd, degrees)")
    p.add_argument("--position-noise", type=float, default=0.0, metavar="MM", help="position noise (sd, mm)")
    p.add_argument("--drop", type=float, default=0.0, metavar="P", help="probability of losing a byte")
    p.add_argument("--garbage", type=float, default=0.0, metavar="P",
                   help="probability of random bytes before a frame")
    p.add_argument("--baud", type=int, metavar="B",
                   help="the device's baud switch: a driver at another rate reads garbage")
    p.add_argument("--wrong-baud", action="store_true", help="garble every byte (a baud mismatch)")
    p.add_argument("--disconnect-at", type=float, metavar="S", help="fail S seconds into the stream")
    p.add_argument("--disconnect-for", type=float, default=1.0, metavar="S", help="outage length (default 1)")
    p.add_argument("--disconnect-mode", choices=["reopen", "silent"], default="reopen",
                   help="reopen: hang up and publish a new pty under --link; silent: stop answering")
    p.add_argument("--link", metavar="PATH", help="stable symlink to the pty (survives a reopen)")
    p.add_argument("--duration", type=float, metavar="S", help="exit after S seconds")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--write-log", metavar="FILE",
                   help="on exit, save the monotonic time of every frame's last byte (JSON)")
    p.set_defaults(func=run)


def build(args):
    """The emulator described by parsed ``args`` (not started)."""
    from ..capture.devices import make_emulator
    from ..capture.emulator import Faults
    from ..capture.motion import ClipMotion, SyntheticMotion
    from ..model.clip import load_clip
    try:
        faults = Faults(noise_deg=args.noise, position_noise_mm=args.position_noise, drop=args.drop,
                        garbage=args.garbage, baud=args.baud, wrong_baud=args.wrong_baud,
                        disconnect_at=args.disconnect_at, disconnect_for=args.disconnect_for,
                        disconnect_mode=args.disconnect_mode)
    except ValueError as e:
        raise SignRetargetError(str(e)) from None
    motion = (ClipMotion(load_clip(args.clip), lead=args.lead, loop=not args.no_loop)
              if args.clip else SyntheticMotion(lead=args.lead))
    opts = dict(motion=motion, rate=args.rate, faults=faults, link=args.link, seed=args.seed,
                log_writes=bool(args.write_log), side=args.hand)
    if args.device == "cyberglove":
        opts["n_sensors"] = args.sensors
    elif args.device == "5dt":
        opts["trailer"] = 0x55 if args.trailer else None
    elif args.device == "fastrak":
        opts["stations"] = args.stations
    else:
        opts["birds"] = args.stations
    try:
        return make_emulator(args.device, **opts)
    except (ValueError, OSError) as e:
        raise SignRetargetError(f"cannot start the {args.device} emulator: {e}") from None


def _terminate(signum, frame):
    raise KeyboardInterrupt


def run(args):
    emu = build(args)
    if threading_main():
        signal.signal(signal.SIGTERM, _terminate)
    emu.start()
    print(emu.port, flush=True)
    print(f"{args.device} emulator on {emu.port} (pty {emu.pty.slave_path}); Ctrl-C stops",
          file=sys.stderr, flush=True)
    end = None if args.duration is None else time.monotonic() + args.duration
    try:
        while end is None or time.monotonic() < end:
            time.sleep(0.05 if end is None else max(0.0, min(0.05, end - time.monotonic())))
    except KeyboardInterrupt:
        pass
    finally:
        emu.stop()
        if args.write_log:
            from ..io.atomic import write_json_atomic
            write_json_atomic(args.write_log, {"emulator": emu.describe(),
                                               "frames_sent": emu.frames_sent,
                                               "overflowed": emu.frames_overflowed,
                                               "write_ns": emu.write_log})
    return 0


def threading_main() -> bool:
    import threading
    return threading.current_thread() is threading.main_thread()
