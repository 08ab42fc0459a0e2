"""Where word reviews are stored: beside a user library, in the user's data folder for
the bundled (installed, never written) library and any read-only one."""

import json
import os
import shutil
import subprocess
import sys

import pytest

from core.io.resources import library_dir
from core.io.userdata import ENV, user_data_dir
from core.model.reviews import FILE, WordReview, load_reviews, reviews_file


def _listing(folder):
    return sorted((p.name, p.stat().st_mtime_ns) for p in folder.iterdir())


def test_bundled_library_reviews_go_to_the_user_data_folder(_isolated_data_dir):
    before = _listing(library_dir())
    store = load_reviews(library_dir())
    store.set(WordReview("EYE", "Lisa", "needs-work", "anna", note="on the nose"))
    path = store.save()
    assert path == _isolated_data_dir / "reviews" / "bundled" / FILE
    assert _listing(library_dir()) == before                 # the installed folder is untouched
    assert not (library_dir() / FILE).exists()
    again = load_reviews(library_dir() / "library.json")         # found again, also from the index
    assert again.get("eye", "lisa").note == "on the nose"


def test_user_library_keeps_its_reviews_beside_it(small_library):
    folder = small_library.folder
    assert reviews_file(folder) == folder / FILE
    store = load_reviews(folder)
    store.set(WordReview("FIGHT", "Joe", "approved", "ben"))
    assert store.save() == folder / FILE
    assert not (user_data_dir() / "reviews").exists()


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0,
                    reason="needs a user whom file modes restrict (not root)")
def test_read_only_library_reads_shipped_reviews_and_saves_to_user_data(small_library):
    folder = small_library.folder
    store = load_reviews(folder)
    store.set(WordReview("FIGHT", "Joe", "approved", "ben"))
    store.save()
    os.chmod(folder, 0o555)
    try:
        shipped = load_reviews(folder)                        # the library's own file is read
        assert shipped.status("FIGHT", "Joe") == "approved"
        shipped.set(WordReview("EYE", "Lisa", "needs-work", "anna"))
        path = shipped.save()
        assert path.parent.parent == user_data_dir() / "reviews"
        assert load_reviews(folder).status("EYE", "Lisa") == "needs-work"
    finally:
        os.chmod(folder, 0o755)


def test_review_word_cli_on_the_bundled_library(tmp_path):
    env = dict(os.environ, **{ENV: str(tmp_path / "data")})
    cmd = [sys.executable, "-m", "core", "review-word", "EYE", "--library", str(library_dir()),
           "--target", "Lisa", "--status", "approved", "--reviewer", "cli"]
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    saved = json.loads((tmp_path / "data" / "reviews" / "bundled" / FILE).read_text())
    assert [x["gloss"] for x in saved["reviews"]] == ["EYE"]
    listed = subprocess.run(cmd[:4] + ["--library", str(library_dir())], env=env,
                            capture_output=True, text=True, timeout=120)
    assert listed.returncode == 0 and "EYE" in listed.stdout and "approved" in listed.stdout
    assert not (library_dir() / FILE).exists()


def test_copied_library_gets_its_own_store(tmp_path, lib):
    """Two copies of one read-only library do not share a store (key: name + path hash)."""
    a = reviews_file(library_dir())
    copy = tmp_path / "library"
    shutil.copytree(library_dir(), copy)
    assert reviews_file(copy) == copy / FILE and a != copy / FILE
