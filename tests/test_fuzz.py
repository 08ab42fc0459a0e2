"""Fuzzing every loader, the serial parsers and the command line with mutated bundled files.

The default run tries a bounded number of inputs per target (about 40 s in all);
``pytest -m fuzz tests/test_fuzz.py`` runs the long version (10,000 inputs per
target; the numbers are in docs/formats.md).  The contract checked:

* a loader either returns or raises :class:`core.errors.FormatError` -- no other
  exception, ever (and a BVH content error always names its line);
* nothing it returns holds NaN or infinity, and what it returns can be saved
  again (the values do not break later steps);
* a serial parser never raises;
* the command line exits 0 or 2 with no traceback.
"""

import contextlib
import io as _io
import json
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from core.formats.bvh import reader as B
from core.capture.cyberglove import CyberGloveParser, encode_record
from core.capture.dt5 import DataGlove5Parser, encode_packet
from core.model.character import load_character
from core.cli import main
from core.model.clip import load_clip
from core.errors import FormatError
from core.model.library import load_library
from core.io.resources import characters_dir, library_dir

SHORT, LONG = 60, 10_000
TINY = Path(__file__).parent / "data" / "tiny.bvh"
#: seconds one input may take in any reader (issue 25.3: no hangs); generous for a slow CI
HANG_S = 30


class Hang(BaseException):
    """An input kept a reader busy past :data:`HANG_S` (BaseException: no reader catches it)."""


@contextlib.contextmanager
def budget(seconds=HANG_S):
    """Fail the input that takes longer than ``seconds`` (SIGALRM; main thread only)."""
    import signal
    if not hasattr(signal, "SIGALRM"):
        yield
        return

    def hang(*_):
        raise Hang(f"input took more than {seconds} s")
    old = signal.signal(signal.SIGALRM, hang)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def _settings(n):
    return settings(max_examples=n, deadline=None, database=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.filter_too_much])


@pytest.fixture(scope="module")
def work():
    with tempfile.TemporaryDirectory() as d:
        yield Path(d)


# ---- inputs ---------------------------------------------------------------------------------
SPECIAL = [b"NaN", b"Infinity", b"-Infinity", b"1e400", b"-1e308", b"1e-320", b"0", b"-1",
           b"9" * 5000, b'"abc"', b"[]", b"{}", b"null", b"true", b'"\\ud800"', b"[" * 300,
           b"\x00", b"\xff\xfe", b"\xc2\xb2", b'"/dev/zero"', b'"../../etc/passwd"',
           b"1000000000000", b"\n", b"}", b"]"]

mutation = st.one_of(
    st.tuples(st.just("flip"), st.integers(0, 10**9), st.integers(0, 255)),
    st.tuples(st.just("insert"), st.integers(0, 10**9), st.sampled_from(SPECIAL)),
    st.tuples(st.just("replace"), st.integers(0, 10**9), st.sampled_from(SPECIAL)),
    st.tuples(st.just("delete"), st.integers(0, 10**9), st.integers(1, 200)),
    st.tuples(st.just("truncate"), st.integers(0, 10**9), st.just(0)),
    st.tuples(st.just("dup"), st.integers(0, 10**9), st.integers(1, 400)),
)


def mutate(data: bytes, ops) -> bytes:
    """Apply byte-level ``ops`` (see :data:`mutation`) to ``data``."""
    b = bytearray(data)
    for kind, pos, arg in ops:
        i = pos % (len(b) + 1)
        if kind == "flip" and b:
            b[min(i, len(b) - 1)] = arg
        elif kind == "insert":
            b[i:i] = arg
        elif kind == "replace":   # replace the token (run of non-separators) at i
            j = i
            while j < len(b) and b[j] not in b' ,:[]{}\n\t':
                j += 1
            b[i:j] = arg
        elif kind == "delete":
            del b[i:i + arg]
        elif kind == "truncate":
            del b[i:]
        elif kind == "dup":
            b[i:i] = b[i:i + arg]
    return bytes(b)


json_value = st.recursive(
    st.none() | st.booleans() | st.integers(-10**30, 10**30)
    | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=20),
    lambda kids: st.lists(kids, max_size=4) | st.dictionaries(st.text(max_size=8), kids, max_size=4),
    max_leaves=12)


def _paths(doc, prefix=()):
    yield prefix
    if isinstance(doc, dict):
        for k, v in list(doc.items())[:80]:
            yield from _paths(v, prefix + (k,))
    elif isinstance(doc, list):
        for k, v in list(enumerate(doc))[:6]:
            yield from _paths(v, prefix + (k,))


def structural(doc, picks, values, drops):
    """Replace (or delete) values at paths of a decoded document."""
    doc = json.loads(json.dumps(doc))
    paths = list(_paths(doc))
    for pick, value, drop in zip(picks, values, drops):
        path = paths[pick % len(paths)]
        if not path:
            continue
        parent = doc
        try:
            for k in path[:-1]:
                parent = parent[k]
            if drop and isinstance(parent, dict):
                parent.pop(path[-1], None)
            else:
                parent[path[-1]] = value
        except (KeyError, IndexError, TypeError):
            pass
    return json.dumps(doc, allow_nan=True).encode()


json_edit = st.tuples(st.lists(st.integers(0, 10**6), min_size=1, max_size=3),
                      st.lists(json_value, min_size=3, max_size=3),
                      st.lists(st.booleans(), min_size=3, max_size=3))
json_input = st.one_of(st.tuples(st.just("bytes"), st.lists(mutation, min_size=1, max_size=4)),
                       st.tuples(st.just("json"), json_edit))


def make_input(seed: bytes, how) -> bytes:
    kind, arg = how
    if kind == "bytes":
        return mutate(seed, arg)
    return structural(json.loads(seed), *arg)


# ---- the contract -----------------------------------------------------------------------------
def finite(*values):
    for v in values:
        if isinstance(v, np.ndarray):
            assert v.dtype.kind not in "fc" or np.isfinite(v).all()
        elif isinstance(v, float):
            assert math.isfinite(v)
        elif isinstance(v, dict):
            finite(*v.values())
        elif isinstance(v, (list, tuple)):
            finite(*v)


def loads_or_format_error(fn, *args):
    try:
        return fn(*args)
    except FormatError as e:
        assert "\n" not in str(e)
        return None


SEEDS = {}


def seed(name):
    if name not in SEEDS:
        SEEDS[name] = {"clip": (library_dir() / "eye.sgclip").read_bytes(),
                       "character": (characters_dir() / "Joe.character.json").read_bytes(),
                       "library": (library_dir() / "library.json").read_bytes(),
                       "bvh": TINY.read_bytes(),
                       "mapping": json.dumps(_mapping_seed()).encode(),
                       "bvh_project": _project_bvh_seed()}[name]
    return SEEDS[name]


def _project_bvh_seed() -> bytes:
    """A project-skeleton BVH (our joints, humanoid): the import's checks get exercised."""
    from core.formats.bvh.convert import bvh_from_clip
    from core.model.characters import get_character
    clip = load_clip(library_dir() / "eye.sgclip")
    return B.format_bvh(bvh_from_clip(clip, get_character("Joe"), "m", True), 5).encode()


def _mapping_seed():
    from core.skeletons.model import identity_mapping
    return identity_mapping()


def check_clip(work, how):
    p = work / "f.sgclip"
    p.write_bytes(make_input(seed("clip"), how))
    c = loads_or_format_error(load_clip, p)
    if c is not None:
        finite(c.dof, c.root, c.fps, c.provenance, c.extra, [pin.weight for pin in c.pins])
        n = json.loads(p.read_bytes()).get("n_frames")   # issue 27.10
        assert n is None or n == c.n_frames
        c.save(work / "back.sgclip")


def check_character(work, how):
    p = work / "f.character.json"
    p.write_bytes(make_input(seed("character"), how))
    c = loads_or_format_error(load_character, p)
    if c is not None:
        finite(c.offsets, c.limits, c.point_offset, c.body, c.measures)
        palm = c.body["palm"]   # issue 25.4: body sizes are positive
        assert all(palm[k] > 0 for k in ("length", "width", "thickness"))
        c.key_measures()
        c.save(work / "back.character.json")


def check_library(work, how):
    lib = work / "lib"
    lib.mkdir(exist_ok=True)
    for name in ("eye.sgclip", "nose.sgclip"):
        if not (lib / name).exists():
            (lib / name).write_bytes((library_dir() / name).read_bytes())
    (lib / "library.json").write_bytes(make_input(seed("library"), how))
    got = loads_or_format_error(load_library, lib)
    if got is not None:
        finite([e.fps for e in got.entries], got.provenance)
        for e in got.entries:
            c = loads_or_format_error(got.load, e)
            if c is not None:
                finite(c.dof)
                # issue 25.4: the index never shows numbers its clip does not have
                assert (e.frames, e.fps) == (c.n_frames, c.fps), (e, c.n_frames, c.fps)
                assert not c.gloss or e.gloss == c.gloss


def check_mapping(work, how):
    from core.model.skeleton import JOINT_NAMES
    from core.skeletons.model import read_mapping_file
    p = work / "f.mapping.json"
    p.write_bytes(make_input(seed("mapping"), how))
    got = loads_or_format_error(read_mapping_file, p, list(JOINT_NAMES))
    if got is not None:
        assert all(isinstance(k, str) and (v is None or v in JOINT_NAMES) for k, v in got.items())


def check_bvh(work, ops):
    p = work / "f.bvh"
    p.write_bytes(mutate(seed("bvh"), ops))
    try:
        b = B.read_bvh(p)
    except FormatError as e:   # every content error names its line
        assert e.line and "\n" not in str(e), str(e)
        return
    if b is not None:
        finite(b.frames, [j.offset for j in b.joints], b.frame_time)
        loads_or_format_error(b.describe)
        B.parse_bvh(B.format_bvh(b))


def check_bvh_import(work, ops):
    """A humanoid BVH through the whole import: every error names the file and its line."""
    from core.formats.bvh.convert import clip_from_bvh
    p = work / "g.bvh"
    p.write_bytes(mutate(seed("bvh_project"), ops))
    try:
        clip, _ch, _report = clip_from_bvh(p)
    except FormatError as e:
        assert e.path == str(p) and e.line and "\n" not in str(e), str(e)
        return
    finite(clip.dof, clip.root, clip.fps)


def _glove_stream(rng, ts):
    return b"".join(encode_record(rng.integers(1, 255, 22), status=int(rng.integers(0, 8)),
                                  timestamp=bytes(rng.integers(0, 256, 5).tolist()) if ts else None)
                    for _ in range(6))


def check_serial(ops, seed_, chunks):
    rng = np.random.default_rng(seed_)
    streams = [(CyberGloveParser(22, True, True), _glove_stream(rng, True)),
               (CyberGloveParser(22, True, False), _glove_stream(rng, False)),
               (CyberGloveParser(18, False, False), b"".join(encode_record(rng.integers(1, 255, 18)) for _ in range(6))),
               (DataGlove5Parser(checksum=True), b"".join(encode_packet(rng.integers(0, 256, 5), 3, 4) for _ in range(6))),
               (DataGlove5Parser(trailer=True, checksum=True),
                b"".join(encode_packet(rng.integers(0, 256, 5), 3, 4, 0x55) for _ in range(6))),
               (DataGlove5Parser(), b"".join(encode_packet(rng.integers(0, 256, 5), 3, 4) for _ in range(6)))]
    for p, data in streams:
        data = mutate(data, ops)
        cuts = sorted({c % (len(data) + 1) for c in chunks})
        for a, b in zip([0] + cuts, cuts + [len(data)]):
            for r in p.feed(data[a:b]):
                assert len(r.raw) in (5, 18, 22)
        p.flush()
        assert p.stats.bytes == len(data)


def check_cli(work, kind, how):
    name = {"clip": "f.sgclip", "character": "f.character.json", "bvh": "f.bvh"}[kind]
    p = work / "cli" / name
    p.parent.mkdir(exist_ok=True)
    data = mutate(seed(kind), how[1]) if kind == "bvh" else make_input(seed(kind), how)
    p.write_bytes(data)
    cmds = [["info", str(p)]]
    if kind == "clip":
        cmds.append(["retarget", str(p), "--target", "Lisa", "-o", str(work / "cli" / "o.sgclip")])
    if kind == "bvh":
        cmds.append(["convert", str(p), str(work / "cli" / "o.sgclip")])
    for cmd in cmds:
        out = work / "cli" / "o.sgclip"
        if out.exists():
            out.unlink()
        err = _io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(_io.StringIO()):
            rc = main(cmd)
        assert rc in (0, 2), (cmd, err.getvalue())
        assert "Traceback" not in err.getvalue() and err.getvalue().count("\n") <= 1, err.getvalue()
        if rc == 2:   # refused: nothing written (issue 27.9)
            assert not out.exists(), (cmd, err.getvalue())
            assert not [q for q in (work / "cli").iterdir() if ".sr-tmp-" in q.name]


bvh_ops = st.lists(mutation, min_size=1, max_size=4)
serial_args = dict(ops=st.lists(mutation, min_size=0, max_size=4), seed_=st.integers(0, 2**16),
                   chunks=st.lists(st.integers(0, 10**6), max_size=6))
cli_args = dict(kind=st.sampled_from(["clip", "character", "bvh"]),
                how=st.one_of(st.tuples(st.just("bytes"), st.lists(mutation, min_size=1, max_size=3)),
                              st.tuples(st.just("json"), json_edit)))


def fuzz(n, check, hang=True, **strategies):
    """``check`` on ``n`` inputs drawn from ``strategies``, each within the hang budget."""
    @_settings(n)
    @given(**strategies)
    def run(**inputs):
        with budget() if hang else contextlib.nullcontext():
            check(**inputs)
    run()


def runs(short, long):
    """A short run in the default test run, a long one under ``pytest -m fuzz``."""
    return pytest.mark.parametrize("n", [pytest.param(short, id="short"),
                                         pytest.param(long, id="long", marks=pytest.mark.fuzz)])


def _cli(work, kind, how):
    if kind == "bvh" and how[0] == "json":
        how = ("bytes", [("flip", 0, 0)])
    check_cli(work, kind, how)


# ---- the targets ----------------------------------------------------------------------------
@runs(SHORT, LONG)
@pytest.mark.parametrize("check", [check_clip, check_character, check_library, check_mapping],
                         ids=["clip", "character", "library", "mapping"])
def test_json_loaders(work, check, n):
    fuzz(n, lambda how: check(work, how), how=json_input)


@runs(SHORT, LONG)
@pytest.mark.parametrize("check", [check_bvh, check_bvh_import], ids=["reader", "import"])
def test_bvh(work, check, n):
    fuzz(n, lambda ops: check(work, ops), ops=bvh_ops)


@runs(SHORT, LONG)
def test_serial_parsers(n):
    fuzz(n, check_serial, hang=False, **serial_args)


@runs(20, 1000)
def test_cli_never_shows_a_traceback(work, n):
    fuzz(n, lambda kind, how: _cli(work, kind, how), **cli_args)


def test_deep_bvh_within_the_budget(work):
    """5,000 nested joints (issue 25.3): read and described within the hang budget."""
    lines = ["HIERARCHY", "ROOT r", "{", "OFFSET 0 0 0", "CHANNELS 3 Xposition Yposition Zposition"]
    for k in range(5000):
        lines += [f"JOINT j{k}", "{", "OFFSET 0 1 0", "CHANNELS 0"]
    lines += ["End Site", "{", "OFFSET 0 1 0", "}"] + ["}"] * 5001
    lines += ["MOTION", "Frames: 1", "Frame Time: 0.04", "0 0 0"]
    p = work / "deep.bvh"
    p.write_text("\n".join(lines) + "\n")
    err = _io.StringIO()
    with budget(), contextlib.redirect_stderr(err), contextlib.redirect_stdout(_io.StringIO()):
        assert main(["info", str(p)]) in (0, 2)
        assert main(["convert", str(p), str(work / "deep.sgclip")]) in (0, 2)
