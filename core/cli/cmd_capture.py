"""signretarget capture: record a take from a glove and a tracker without the GUI."""

from __future__ import annotations

import sys
import time

from ..errors import SignRetargetError


def register(sub):
    p = sub.add_parser("capture", help="record a take from a data glove and a position tracker",
                       description="Record a take from a CyberGlove or 5DT Data Glove 5 and/or a FASTRAK or Flock of Birds "
                                   "(real devices or `signretarget emulate`) into a clip. PORT is a "
                                   "path (a typed /dev/pts/N works) or a pyserial URL.")
    p.add_argument("--glove", metavar="cyberglove:PORT|5dt:PORT")
    p.add_argument("--tracker", metavar="fastrak:PORT|flock:PORT")
    p.add_argument("-o", "--output", metavar="TAKE.sgclip", help="the take to write (atomically)")
    p.add_argument("--duration", type=float, default=10.0, metavar="S",
                   help="seconds to record (default 10; Ctrl-C stops early and keeps the take)")
    p.add_argument("--rest", type=float, default=1.0, metavar="S",
                   help="seconds in the rest pose before recording, to align the tracker (default 1)")
    p.add_argument("--fps", type=float, default=100.0, help="frame rate of the take (default 100)")
    p.add_argument("--hand", choices=["auto", "l", "r"], default="auto",
                   help="captured side (auto: the glove's handedness, else r)")
    p.add_argument("--glove-calibration", metavar="FILE", help="performer's glove calibration (JSON)")
    p.add_argument("--tracker-calibration", metavar="FILE",
                   help="tracker-to-body calibration (JSON, as saved in a take); skips --rest")
    p.add_argument("--stations", metavar="MAP",
                   help="which station sits where, e.g. 1=upper_arm,2=forearm,3=hand,4=chest")
    p.add_argument("--glove-baud", type=int, metavar="B")
    p.add_argument("--tracker-baud", type=int, metavar="B")
    p.add_argument("--ascii", action="store_true", help="FASTRAK ASCII records instead of binary")
    p.add_argument("--inches", action="store_true", help="FASTRAK positions in inches")
    p.add_argument("--birds", type=int, default=3, help="Flock of Birds: number of birds (default 3)")
    p.add_argument("--conjugate", action="store_true", help="Flock: conjugate the quaternion")
    p.add_argument("--gloss", default="", help="gloss of the take")
    p.add_argument("--quiet", action="store_true")
    g = p.add_argument_group("guided glove calibration (instead of recording a take)")
    g.add_argument("--calibrate-glove", metavar="FILE",
                   help="walk through the reference hand poses and save the performer's calibration")
    g.add_argument("--performer", default="", help="performer's name, stored in the calibration")
    g.add_argument("--pose-seconds", type=float, default=3.0, metavar="S",
                   help="time per pose: the first 40%% to settle, the next half sampled (default 3)")
    g.add_argument("--no-prompt", action="store_true",
                   help="do not wait for Enter before each pose (timed only)")
    p.set_defaults(func=run)


def build_session(args, on_event=None):
    """A :class:`CaptureSession` from parsed arguments (not started)."""
    from ..capture.armmodel import TrackerCalibration, parse_assignment
    from ..capture.devices import make_driver, parse_spec
    from ..capture.handmodel import load_glove_calibration
    from ..capture.session import CaptureSession
    from ..model.clip import read_json
    if not args.glove and not args.tracker:
        raise SignRetargetError("give --glove, --tracker or both")
    glove = tracker = None
    if args.glove:
        name, port = parse_spec(args.glove, "glove")
        glove = make_driver(name, port, baud=args.glove_baud)
    if args.tracker:
        name, port = parse_spec(args.tracker, "tracker")
        if name == "fastrak":
            tracker = make_driver(name, port, baud=args.tracker_baud, binary=not args.ascii,
                                  units="inch" if args.inches else "cm")
        else:
            tracker = make_driver(name, port, baud=args.tracker_baud, birds=args.birds,
                                  conjugate=args.conjugate)
    side = None if args.hand == "auto" else args.hand
    gcal = load_glove_calibration(args.glove_calibration) if args.glove_calibration else None
    if gcal is not None and side is None:
        side = gcal.side
    tcal = None
    if args.tracker_calibration:
        d = read_json(args.tracker_calibration, "tracker calibration")
        d = (d.get("provenance", {}).get("calibration", {}).get("tracker")
             if d.get("format") == "signretarget-clip" else d)
        tcal = TrackerCalibration.from_dict(d or {}, args.tracker_calibration)
    elif args.stations:
        try:
            tcal = TrackerCalibration(parse_assignment(args.stations, side or "r"))
        except ValueError as e:
            raise SignRetargetError(str(e)) from None
    try:
        return CaptureSession(glove, tracker, side=side, glove_calibration=gcal,
                              tracker_calibration=tcal, fps=args.fps, on_event=on_event)
    except ValueError as e:
        raise SignRetargetError(str(e)) from None


def calibrate_glove(args, session, say) -> int:
    """The guided procedure: each reference pose held, sampled, then one fit per sensor."""
    from ..capture.handmodel import GuidedCalibration
    info = session.infos["glove"]
    guided = GuidedCalibration(info["sensors"], session.side, performer=args.performer)
    S = args.pose_seconds
    start = time.monotonic()
    for k, (name, text) in enumerate(guided.steps):
        if args.no_prompt:   # a fixed schedule from the start: sleeps that run late do not add up
            say(f"pose {k + 1}/{len(guided.steps)} '{name}': {text}")
            t_pose = start + k * S
        else:
            say(f"pose {k + 1}/{len(guided.steps)} '{name}': {text} Press Enter when holding it.")
            sys.stdin.readline()
            t_pose = time.monotonic()
        time.sleep(max(0.0, t_pose + 0.4 * S - time.monotonic()))
        raw = session.glove_samples(max(0.05, t_pose + 0.9 * S - time.monotonic()))
        if not len(raw):
            raise SignRetargetError(f"no glove records during pose {name!r}")
        guided.add(name, raw)
    try:
        cal = guided.fit()
    except ValueError as e:
        raise SignRetargetError(f"glove calibration failed: {e}") from None
    cal.save(args.calibrate_glove)
    say(f"saved {args.calibrate_glove}; sensors kept at their default range: "
        f"{', '.join(guided.unfitted) or 'none'}")
    return 0


def run(args):
    if not (args.duration > 0) or not (args.pose_seconds > 0):
        raise SignRetargetError("--duration and --pose-seconds must be positive")
    if not args.output and not args.calibrate_glove:
        raise SignRetargetError("give -o TAKE.sgclip (or --calibrate-glove FILE)")
    if args.calibrate_glove and not args.glove:
        raise SignRetargetError("--calibrate-glove needs --glove")
    say = (lambda *a: None) if args.quiet else (lambda *a: print(*a, file=sys.stderr, flush=True))
    session = build_session(args, on_event=lambda e: say(f"[{e['t_s']:8.3f}] {e['device']}: "
                                                         f"{e['kind']}: {e['message']}"))
    session.start()
    if args.calibrate_glove:
        try:
            return calibrate_glove(args, session, say)
        finally:
            session.stop()
    try:
        tcal = session.tracker_calibration
        if tcal is not None and not tcal.aligned:
            say(f"hold the rest pose (arms hanging, palms to the thighs) for {args.rest:g} s")
            session.calibrate_rest(args.rest)
        session.start_recording()
        say(f"recording {args.duration:g} s ...")
        try:
            end = time.monotonic() + args.duration
            while time.monotonic() < end:
                time.sleep(min(0.05, max(0.0, end - time.monotonic())))
        except KeyboardInterrupt:
            say("stopped early; keeping the take")
        clip = session.stop_recording(gloss=args.gloss)
    finally:
        session.stop()
    clip.save(args.output)
    prov = clip.provenance
    say(f"saved {args.output}: {clip.n_frames} frames at {clip.fps:g} fps, samples {prov['samples']}")
    for role, st in prov["stats"].items():
        say(f"  {role}: {st['records']} records, {st['bad_records']} bad, "
            f"{st['skipped_bytes']} bytes skipped, {st['resyncs']} resyncs")
    for role, gaps in prov["gaps_s"].items():
        if gaps:
            say(f"  {role}: gaps (s) {gaps}")
    return 0
