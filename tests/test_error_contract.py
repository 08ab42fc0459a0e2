"""The error contract of issues 25 and 27: bounded reads, no hangs, messages that name
the file (and the line), strict mappings, consistency between files, outputs that are
not plain files, commands that write only when they succeed, validated options."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TINY = Path(__file__).parent / "data" / "tiny.bvh"


def _py(code: str, timeout: float = 120, cwd=None, **kw):
    env = dict(os.environ, PYTHONPATH=str(ROOT), OPENBLAS_NUM_THREADS="1",
               NUMBA_NUM_THREADS="1")
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                          text=True, timeout=timeout, env=env, cwd=cwd or ROOT, **kw)


# ---- a. 27.11: reading allocates in proportion to the file ---------------------------------
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="RLIMIT_AS, /proc")
def test_small_bvh_reads_under_an_address_space_limit():
    """With 512 MiB of address space left, a small BVH reads (it used to reserve 1 GiB)."""
    r = _py(f"""
        import resource, re
        from core.formats.bvh.reader import read_bvh
        from core.io import read_bytes
        vm = int(re.search(r"VmSize:\\s+(\\d+) kB", open("/proc/self/status").read()).group(1))
        limit = vm * 1024 + 512 * 1024 * 1024
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
        b = read_bvh({str(TINY)!r})
        data = read_bytes({str(TINY)!r}, "BVH file", 1024 ** 3)
        print("ok", len(b.joints), len(data))
    """)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.startswith("ok ")


def test_read_bytes_limits_and_growth(tmp_path):
    from core.errors import FormatError
    from core.io import read_bytes
    p = tmp_path / "f.bin"
    p.write_bytes(b"x" * 1000)
    assert read_bytes(p, "file", 1000) == b"x" * 1000
    with pytest.raises(FormatError, match="too large"):
        read_bytes(p, "file", 999)
    p.write_bytes(b"")
    assert read_bytes(p, "file", 10) == b""


# ---- b. 25.3: no hangs -----------------------------------------------------------------------
MOCAPBANK = Path("/work/shared/data/third_party_bvh/test_mocapbank.bvh")
if not MOCAPBANK.exists():
    MOCAPBANK = ROOT / "tests" / "data" / "real_bvh" / "bvhtools" / "test_mocapbank.bvh"


def deep_chain_bvh(src: Path, n: int, under: str) -> str:
    """``src`` with a chain of ``n`` nested channel-less joints under joint ``under``."""
    import re
    out, inside, done = [], False, False
    for line in src.read_text().splitlines():
        out.append(line)
        if not done and re.match(rf"\s*(ROOT|JOINT)\s+{under}\s*$", line):
            inside = True
        if inside and not done and line.strip().startswith("CHANNELS"):
            for k in range(n):
                out += [f"JOINT deep{k}", "{", "OFFSET 0 0.1 0", "CHANNELS 0"]
            out += ["End Site", "{", "OFFSET 0 1 0", "}"] + ["}"] * n
            done = True
    assert done
    return "\n".join(out) + "\n"


@pytest.mark.skipif(not MOCAPBANK.exists(), reason="needs the MocapBank sample")
@pytest.mark.parametrize("under", ["Hips", "Head"])
def test_five_thousand_nested_joints_describe_quickly(tmp_path, under):
    """A ~390 KB BVH with 5,000 nested JOINTs: info used to take minutes (a subtree search
    per unused joint, each child lookup a scan of all joints)."""
    import time
    from core.cli.cmd_info import describe
    p = tmp_path / "deep.bvh"
    p.write_text(deep_chain_bvh(MOCAPBANK, 5000, under))
    t = time.process_time()   # CPU time: a busy shared machine does not make it fail
    d = describe(str(p))
    took = time.process_time() - t
    assert d["joints"] == 5000 + 19
    assert took < 20, f"info took {took:.1f} s of CPU"
    why = d["theirs_unused"]
    if under == "Head":   # below the mapped head: nothing mapped below
        assert why["deep0"].endswith("not used (no mapped joint below it)")


def _why_by_search(bvh, idx):
    """The definition: breadth-first search below, any mapped joint above."""
    mapped_of = {v: k for k, v in idx.items()}
    out = {}
    for i in range(len(bvh.joints)):
        todo, below = list(bvh.children(i)), None
        while todo:
            j = todo.pop(0)
            if j in mapped_of:
                below = mapped_of[j]
                break
            todo += bvh.children(j)
        p, above = bvh.joints[i].parent, False
        while p >= 0:
            above = above or p in mapped_of
            p = bvh.joints[p].parent
        out[i] = (below, above)
    return out


@pytest.mark.skipif(not MOCAPBANK.exists(), reason="needs the MocapBank sample")
def test_linear_mapping_report_agrees_with_the_search(tmp_path):
    from core.formats.bvh.reader import parse_bvh
    from core.skeletons.model import _mapped_around
    text = deep_chain_bvh(MOCAPBANK, 30, "Chest")
    bvh = parse_bvh(text, "x.bvh")
    names = bvh.names
    for picks in ([1, 5, 9], [names.index("deep10"), names.index("Head")], [0], []):
        idx = {f"r{k}": i for k, i in enumerate(picks)}
        below, above = _mapped_around(bvh, idx)
        ref = _why_by_search(bvh, idx)
        assert [(below[i], above[i]) for i in range(len(names))] == [ref[i] for i in
                                                                     range(len(names))]


# ---- c. 25.5 / 27.12: every error names the file, every BVH error its line -------------------
@pytest.fixture(scope="module")
def project_bvh(tmp_path_factory):
    """A project-skeleton BVH written by convert (our joints, our rest pose)."""
    from core.cli import main
    out = tmp_path_factory.mktemp("proj") / "proj.bvh"
    assert main(["convert", str(ROOT / "resources" / "library" / "almost.sgclip"), str(out)]) == 0
    return out


def _edit_offset(text: str, joint: str, new: str) -> tuple:
    lines = text.splitlines()
    k = next(i for i, l in enumerate(lines) if l.strip() == f"JOINT {joint}")
    o = next(i for i in range(k, len(lines)) if lines[i].strip().startswith("OFFSET"))
    lines[o] = lines[o].split("OFFSET")[0] + "OFFSET " + new
    return "\n".join(lines) + "\n", k + 1


@pytest.mark.parametrize("joint, offset, words, at_joint", [
    ("r_elbow", "0.05 -0.3 0", "must point straight down", True),
    ("l_elbow", "0 0 0", "cannot build a character from this skeleton", False),   # the root's
])
def test_character_checks_of_a_bvh_name_file_and_line(tmp_path, project_bvh, joint, offset, words,
                                                      at_joint):
    from core.errors import FormatError
    from core.formats.bvh.convert import character_from_bvh, clip_from_bvh
    text, line = _edit_offset(project_bvh.read_text(), joint, offset)
    if not at_joint:
        line = 2   # ROOT
    p = tmp_path / "bent.bvh"
    p.write_text(text)
    for load in (character_from_bvh, clip_from_bvh):
        with pytest.raises(FormatError, match=words) as e:
            load(p)
        assert e.value.path == str(p)
        assert e.value.line == line, str(e.value)
        assert str(e.value).startswith(f"{p}:{line}: ")


def test_merge_without_a_header_names_the_files(tmp_path):
    from core.errors import FormatError
    from core.review.merge import merge_sessions
    a, b = tmp_path / "a.review.jsonl", tmp_path / "b.review.jsonl"
    a.write_text('{"kind": "answer"}\n')
    b.write_text("not json\n")
    with pytest.raises(FormatError, match="no session file has a readable header") as e:
        merge_sessions([a, b])
    assert str(a) in str(e.value) and str(b) in str(e.value)


# ---- d. 27.1: mapping files: strict schema, version and format -------------------------------
BAD_MAPPINGS = [
    ({"joints": {"l_wrist": ["a", "b"]}}, "joints.l_wrist: must be the name of a joint"),
    ({"joints": {"l_wrist": {"x": 1}}}, "joints.l_wrist: must be the name of a joint"),
    ({"joints": {"l_wrist": 3}}, "joints.l_wrist: must be the name of a joint"),
    ({"format": "signretarget-mapping", "version": 99, "joints": {}}, "version: unsupported"),
    ({"format": "other-program", "version": 1, "joints": {}}, "format: not a mapping file"),
    ({"joints": ["Hips"]}, "joints: must be an object"),
    (["joints"], "a mapping file is a JSON object"),
]


@pytest.mark.skipif(not MOCAPBANK.exists(), reason="needs the MocapBank sample")
@pytest.mark.parametrize("doc, words", BAD_MAPPINGS)
def test_bad_mapping_files_are_one_line_exit_2(tmp_path, capsys, doc, words):
    import json
    from core.cli import main
    bvh = tmp_path / "m.bvh"
    bvh.write_bytes(MOCAPBANK.read_bytes())
    m = tmp_path / "bad.json"
    m.write_text(json.dumps(doc))
    out = tmp_path / "o.sgclip"
    for cmd in (["info", str(bvh), "--mapping", str(m)],
                ["convert", str(bvh), str(out), "--mapping", str(m)],
                ["retarget", str(bvh), "--target", "Lisa", "-o", str(out), "--mapping", str(m)]):
        assert main(cmd) == 2, cmd
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and str(m) in err and words in err, err
        assert not out.exists()
    side = tmp_path / "m.mapping.json"    # the same as a side file next to the BVH
    side.write_text(json.dumps(doc))
    assert main(["info", str(bvh)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(side) in err and words in err, err


def test_documented_mapping_files_still_read(tmp_path):
    from core.skeletons.model import read_mapping_file
    p = tmp_path / "m.json"
    p.write_text('{"joints": {"vl1": "j1", "l_index1": null}}')
    assert read_mapping_file(p, ["j1"]) == {"vl1": "j1", "l_index1": None}
    p.write_text('{"format": "signretarget-mapping", "version": 1, "convention": "x", '
                 '"joints": {"vl1": "j1"}}')
    assert read_mapping_file(p, ["j1"]) == {"vl1": "j1"}


# ---- e. 25.4 / 27.10: consistency between files ----------------------------------------------
def _copy_library(tmp_path, n=3):
    import json
    import shutil
    src = ROOT / "resources" / "library"
    d = json.loads((src / "library.json").read_text())
    d["entries"] = d["entries"][:n]
    lib = tmp_path / "L"
    lib.mkdir()
    for e in d["entries"]:
        shutil.copy(src / e["file"], lib / e["file"])
    return lib, d


def test_library_index_that_disagrees_with_its_clips_is_repaired_with_a_note(tmp_path, capsys):
    import json
    from core.cli import main
    from core.model.library import load_library
    from core.model.clip import load_clip
    lib, d = _copy_library(tmp_path)
    truth = [load_clip(lib / e["file"]) for e in d["entries"]]
    d["entries"][0]["frames"] = 999
    d["entries"][1]["fps"] = 7.5
    d["entries"][2]["gloss"] = "WRONG"
    (lib / "library.json").write_text(json.dumps(d))
    L = load_library(lib)
    for e, c in zip(L.entries, truth):
        assert (e.gloss, e.frames, e.fps) == (c.gloss, c.n_frames, c.fps)
    assert len(L.notes) == 3
    assert "frames 999 ->" in L.notes[0] and "fps 7.5 ->" in L.notes[1]
    assert "gloss 'WRONG' ->" in L.notes[2]
    assert main(["info", str(lib)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["repaired"]) == 3


def test_consistent_library_has_no_notes():
    from core.model.library import bundled_library
    assert bundled_library().notes == []


def test_clip_whose_n_frames_differs_from_its_frames_is_refused(tmp_path, capsys):
    import json
    from core.cli import main
    src = json.loads((ROOT / "resources" / "library" / "almost.sgclip").read_text())
    src["n_frames"] = len(src["frames"]) + 5
    p = tmp_path / "x.sgclip"
    p.write_text(json.dumps(src))
    assert main(["info", str(p)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(p) in err and "n_frames" in err


@pytest.mark.parametrize("edit, words", [
    (lambda b: b["palm"].update(width=0), "body.palm.width"),
    (lambda b: b.__setitem__("palm", {}), "body.palm"),
    (lambda b: b["torso"].update(depth=-0.1), "body.torso.depth"),
    (lambda b: b.__setitem__("neck_radius", 0), "body.neck_radius"),
])
def test_character_with_body_sizes_not_positive_is_refused(tmp_path, capsys, edit, words):
    import json
    from core.cli import main
    d = json.loads((ROOT / "resources" / "characters" / "Lisa.character.json").read_text())
    edit(d["body"])
    p = tmp_path / "bad.character.json"
    p.write_text(json.dumps(d))
    assert main(["info", str(p)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(p) in err and words in err, err


def test_character_validate_refuses_a_flat_palm_built_in_memory():
    from core.errors import FormatError
    from core.model.characters import get_character
    ch = get_character("Lisa").copy()
    ch.body["palm"]["thickness"] = 0.0
    with pytest.raises(FormatError, match="body.palm.thickness must be a positive length"):
        ch.validate("x")


# ---- f. 27.8: outputs that are not plain files; writes that fail name the file ---------------
def _write_mapping(tmp_path, out, *extra):
    from core.cli import main
    return main([*extra, "info", str(TINY_HUMANOID(tmp_path)), "--write-mapping", str(out)])


def TINY_HUMANOID(tmp_path):
    p = tmp_path / "in.bvh"
    if not p.exists():
        p.write_bytes(MOCAPBANK.read_bytes())
    return p


@pytest.mark.skipif(not MOCAPBANK.exists(), reason="needs the MocapBank sample")
def test_output_that_is_a_symlink_is_refused_unless_followed(tmp_path, capsys):
    target = tmp_path / "real.json"
    target.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    assert _write_mapping(tmp_path, link) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(link) in err and "symbolic link" in err
    assert link.is_symlink() and target.read_text() == "old"
    assert _write_mapping(tmp_path, link, "--follow-links") == 0
    assert link.is_symlink() and target.read_text().startswith("{")


@pytest.mark.skipif(not MOCAPBANK.exists(), reason="needs the MocapBank sample")
def test_output_that_is_a_fifo_folder_or_device_is_refused(tmp_path, capsys):
    import stat
    fifo = tmp_path / "f.json"
    os.mkfifo(fifo)
    folder = tmp_path / "d.json"
    folder.mkdir()
    outs = [fifo, folder]
    if os.geteuid() == 0:   # a private copy of /dev/null: the device must stay a device
        dev = tmp_path / "null.json"
        os.mknod(dev, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
        outs.append(dev)
    for out in outs:
        before = os.lstat(out).st_mode
        assert _write_mapping(tmp_path, out) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and str(out) in err and "not replacing it" in err
        assert os.lstat(out).st_mode == before
    assert not [p for p in tmp_path.iterdir() if ".sr-tmp-" in p.name]


def test_atomic_write_refuses_non_regular_outputs(tmp_path):
    from core.io.atomic import OutputRefused, follow_links, write_bytes_atomic
    (tmp_path / "d").mkdir()
    with pytest.raises(OutputRefused, match="is a folder"):
        write_bytes_atomic(tmp_path / "d", b"x")
    (tmp_path / "t").write_bytes(b"old")
    (tmp_path / "l").symlink_to(tmp_path / "t")
    with pytest.raises(OutputRefused, match="symbolic link"):
        write_bytes_atomic(tmp_path / "l", b"new")
    follow_links(True)
    try:
        write_bytes_atomic(tmp_path / "l", b"new")
    finally:
        follow_links(False)
    assert (tmp_path / "l").is_symlink() and (tmp_path / "t").read_bytes() == b"new"
    write_bytes_atomic(tmp_path / "plain", b"ok")   # absent and regular files are fine
    write_bytes_atomic(tmp_path / "plain", b"ok2")
    assert (tmp_path / "plain").read_bytes() == b"ok2"


LIB = ROOT / "resources" / "library"


@pytest.mark.parametrize("cmd, named", [
    (["retarget", str(LIB / "almost.sgclip"), "--target", "Lisa", "-o", "r.sgclip"], "r.sgclip"),
    (["clean", str(LIB / "almost.sgclip"), "-o", "c.sgclip"], "c.sgclip"),
    (["review-export-eaf", "--library", str(LIB), "--all", "--words", "ALMOST", "x.eaf"], "x"),
    (["batch", str(LIB), "--targets", "Lisa", "-o", "bo", "--workers", "1", "--quiet"], "bo/"),
])
def test_a_full_disk_is_an_error_naming_the_file(tmp_path, cmd, named):
    """Under a 2 KiB file-size limit (EFBIG, as on a full disk) every writer fails with one
    line naming the file it was writing, and no traceback."""
    r = _py(f"""
        import resource, sys
        from core.cli import main
        resource.setrlimit(resource.RLIMIT_FSIZE, (2048, 2048))
        sys.exit(main({cmd!r}))
    """, timeout=300, cwd=tmp_path)
    assert r.returncode == 2, r.stderr[-1000:]
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in r.stderr
    assert named in err[0] and ("File too large" in err[0]), err[0]
    if cmd[0] != "batch":   # staged: nothing of a failed command is left (a batch resumes)
        assert list(tmp_path.iterdir()) == [], list(tmp_path.iterdir())


# ---- g. 27.9 / 27.3: a failed command writes nothing -----------------------------------------
def test_staged_outputs_appear_only_when_the_block_succeeds(tmp_path):
    from core.io.atomic import staged, write_bytes_atomic
    a, b = tmp_path / "a.txt", tmp_path / "new" / "deep" / "b.txt"
    a.write_bytes(b"old")
    with pytest.raises(RuntimeError):
        with staged():
            write_bytes_atomic(a, b"new")
            write_bytes_atomic(b, b"x")
            assert a.read_bytes() == b"old" and not b.exists()
            raise RuntimeError("later step fails")
    assert a.read_bytes() == b"old" and not (tmp_path / "new").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]
    with staged():
        write_bytes_atomic(a, b"one")
        write_bytes_atomic(a, b"two")      # written twice: the last wins
        write_bytes_atomic(b, b"x")
    assert a.read_bytes() == b"two" and b.read_bytes() == b"x"
    assert not [p for p in tmp_path.rglob("*") if ".sr-tmp-" in p.name]


@pytest.mark.skipif(not MOCAPBANK.exists(), reason="needs the MocapBank sample")
def test_failed_convert_keeps_the_existing_character_file(tmp_path, capsys):
    from core.cli import main
    char = tmp_path / "o.character.json"
    char.write_text("old")
    out = tmp_path / "o.sgclip"
    os.mkfifo(out)   # refused when the clip is written, after the character was
    assert main(["convert", str(MOCAPBANK), str(out), "--save-character", str(char)]) == 2
    assert "not replacing it" in capsys.readouterr().err
    assert char.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o.character.json", "o.sgclip"]


def test_failed_benchmark_export_leaves_no_folder(tmp_path, capsys):
    from core.cli import main
    out = tmp_path / "bx"
    assert main(["benchmark", "export", str(out), "--targets", "Lisa,Nobody", "--quiet"]) == 2
    capsys.readouterr()
    assert list(tmp_path.iterdir()) == []


def test_benchmark_export_on_a_full_disk_leaves_no_folder(tmp_path):
    r = _py("""
        import resource, sys
        from core.cli import main
        resource.setrlimit(resource.RLIMIT_FSIZE, (8192, 8192))
        sys.exit(main(["benchmark", "export", "bx", "--targets", "Lisa", "--quiet",
                       "--no-baselines"]))
    """, timeout=300, cwd=tmp_path)
    assert r.returncode == 2 and "bx/" in r.stderr and ".sr-tmp-" not in r.stderr, r.stderr
    assert list(tmp_path.iterdir()) == []


def test_batch_with_a_truncated_reviews_file_writes_nothing(tmp_path, capsys):
    from core.cli import main
    lib, d = _copy_library(tmp_path, n=2)
    import json
    (lib / "library.json").write_text(json.dumps(d))
    (lib / "reviews.json").write_text('{"format": "signretarget-reviews", "reviews": [')
    out = tmp_path / "out"
    assert main(["batch", str(lib), "--targets", "Lisa", "-o", str(out), "--workers", "1",
                 "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "reviews.json" in err
    assert not out.exists()


# ---- h. 27.6 / 27.7: numeric options with ranges; batch resources ----------------------------
def _cli_exit(argv, capsys):
    from core.cli import main
    try:
        rc = main(argv)
    except SystemExit as e:
        rc = e.code
    return rc, capsys.readouterr().err


@pytest.mark.parametrize("opt, value", [("--lowpass", "0"), ("--lowpass", "-3"),
                                        ("--lowpass", "nan"), ("--resample", "0"),
                                        ("--resample", "1e-9"), ("--resample", "inf"),
                                        ("--savgol", "4,2"), ("--trim", "a:b")])
def test_clean_refuses_numeric_options_out_of_range(tmp_path, capsys, opt, value):
    """Ranges: argparse types (exit 2, naming the option) or, for pairs, one line exit 2."""
    out = tmp_path / "c.sgclip"
    rc, err = _cli_exit(["clean", str(LIB / "almost.sgclip"), "-o", str(out), opt, value], capsys)
    assert rc == 2 and opt in err and value in err, err   # argparse's usage, or one line
    assert "Traceback" not in err and not out.exists()


def test_clean_trim_takes_negative_frames_either_way(tmp_path, capsys):
    from core.model.clip import load_clip
    a, b = tmp_path / "a.sgclip", tmp_path / "b.sgclip"
    assert _cli_exit(["clean", str(LIB / "almost.sgclip"), "-o", str(a), "--trim", "-3:-1"],
                     capsys)[0] == 0
    assert _cli_exit(["clean", str(LIB / "almost.sgclip"), "-o", str(b), "--trim=-3:-1"],
                     capsys)[0] == 0
    assert load_clip(a).n_frames == load_clip(b).n_frames == 3


def test_batch_workers_are_capped_by_tasks_and_cores(capsys):
    from core.batch.runner import worker_count
    cores = os.cpu_count() or 1
    assert worker_count(32, 2) == min(2, cores)
    assert worker_count(None, 1000) == cores
    assert worker_count(1, 5) == 1 and worker_count(4, 0) == 1
    rc, err = _cli_exit(["batch", str(LIB), "--targets", "Lisa", "-o", "x", "--workers", "0"],
                        capsys)
    assert rc == 2 and "argument --workers" in err


def test_batch_unreachable_scheduler_is_a_quick_exit_2(tmp_path, capsys):
    import time
    pytest.importorskip("distributed")
    out = tmp_path / "out"
    t = time.perf_counter()
    rc, err = _cli_exit(["batch", str(LIB), "--targets", "Lisa", "-o", str(out), "--quiet",
                         "--scheduler", "tcp://127.0.0.1:1", "--connect-timeout", "1"], capsys)
    assert rc == 2 and "cannot reach the Dask scheduler" in err, err
    assert time.perf_counter() - t < 60   # 1 s to connect (was 31 s, exit 1); slack for load
    assert not out.exists()


def test_joints_times_frames_is_bounded(tmp_path):
    """A joint-frame bound: many channel-less joints cannot multiply a long take in memory."""
    from core.errors import FormatError
    from core.formats.bvh import reader as B
    lines = ["HIERARCHY", "ROOT r", "{", "OFFSET 0 0 0", "CHANNELS 1 Xposition"]
    for k in range(2000):
        lines += [f"JOINT j{k}", "{", "OFFSET 0 1 0", "CHANNELS 0"]
    lines += ["End Site", "{", "OFFSET 0 1 0", "}"] + ["}"] * 2001
    n = B.MAX_JOINT_FRAMES // 2000 + 10
    lines += ["MOTION", f"Frames: {n}", "Frame Time: 0.01"] + ["0"] * n
    p = tmp_path / "long.bvh"
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(FormatError, match="too much motion") as e:
        B.read_bvh(p)
    assert e.value.path == str(p) and e.value.line
