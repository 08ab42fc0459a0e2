"""evaluate at scale: the sides of the targets over processes give the same result."""

from core.evaluation.evaluate import evaluate_library
from core.model.library import bundled_library, write_library


def _strip(d):
    if isinstance(d, dict):
        return {k: _strip(v) for k, v in d.items() if k not in ("seconds", "timing", "cpu")}
    if isinstance(d, list):
        return [_strip(x) for x in d]
    return d


def test_two_processes_give_the_same_evaluation(tmp_path):
    lib = bundled_library()
    small = write_library(tmp_path / "lib", [lib.load(g) for g in ("EYE", "CLAP", "THINK", "NEAR")],
                          name="Four", character="Joe")
    one = evaluate_library(small, ["YuXin", "Lili"], workers=1)
    two = evaluate_library(small, ["YuXin", "Lili"], workers=2)
    assert _strip(two) == _strip(one)
    assert [t["name"] for t in two["targets"]] == ["YuXin", "Lili"]
    assert two["targets"][0]["after"]["contacts"]["peak_acceleration_m_s2"]["ratio_to_direct_max"] > 0
    assert two["words"][0]["results"]["YuXin"]["after"]["word"] == "EYE"


# ---- the recognizer's pruning at scale --------------------------------------------------

import numpy as np
import pytest

from core.evaluation import dtw_kernel as K
from core.evaluation.features import clip_features
from core.evaluation.recognizer import Recognizer, _flat
from core.evaluation.scale import SyntheticLibrary, synthetic_library
from core.model.characters import get_character
from core.retarget import direct


@pytest.fixture(scope="module")
def big(lib, joe):
    """A recognizer of 1,000 synthetic words (the bundled words and 19 variants of each)."""
    words = synthetic_library([c for _, c in lib.clips()], 1000)
    return words, Recognizer(words, joe)


def test_pruned_search_equals_brute_force_on_1000_words(big):
    """At scale the bounds prune nearly every word, and still never change the decision,
    its cost or the runner-up (direct copies of words and variants onto two targets)."""
    words, rec = big
    for name in ("YuXin", "Lili"):
        t = get_character(name)
        for w in words[7::163]:
            clip = direct(w, t)
            brute = rec.costs(clip, t)
            got = rec.recognize(clip, t)
            order = np.argsort(brute, kind="stable")
            assert (got.nearest, got.second) == (rec.glosses[order[0]], rec.glosses[order[1]])
            assert got.cost == pytest.approx(brute[order[0]], abs=1e-12)
            assert got.second_cost == pytest.approx(brute[order[1]], abs=1e-12)
    assert rec.stats["dtw"] < 0.02 * rec.stats["queries"] * rec.stats["templates"]


def test_first_stage_bounds_are_the_row_by_row_sums(big):
    """The all-templates envelope bound equals the row-by-row sum of :func:`row_bounds`; the
    column bound equals :func:`envelope_bound` over the template's rows, and the mean-frame
    bound never exceeds it."""
    words, rec = big
    t = get_character("Susan")
    X, s, n = _flat([clip_features(direct(words[3], t), t, rec.step)])
    qenv = [e[0] for e in K.envelopes(X[0], X[3], X[4], s, n)]
    rows = K.row_envelope_bounds(X[0], X[3], X[4], 0, n[0], rec._ends, rec._w)
    means = K.mean_column_bounds(rec._mean, rec._len, *qenv, rec._w)
    for k in range(0, len(words), 37):
        env = [e[k] for e in rec._env]
        one = K.row_bounds(X[0], X[3], X[4], np.arange(n[0]), *env, rec._w).sum()
        assert rows[k] == pytest.approx(one, rel=1e-12, abs=1e-12)
        j0, m = rec._start[k], rec._len[k]
        col = K.column_bound(rec._T[0], rec._T[3], rec._T[4], j0, m, *qenv, tuple(env), rec._w)
        assert col == pytest.approx(K.envelope_bound(rec._T[0], rec._T[3], rec._T[4], np.arange(j0, j0 + m),
                                                     *qenv, rec._w), rel=1e-12, abs=1e-12)
        assert means[k] <= col + 1e-12
    assert rows.max() > 0 and means.max() > 0


def test_synthetic_library_evaluates_like_a_library(lib):
    """``evaluate --synthetic``: N words made from the library's, loadable by gloss."""
    syn = SyntheticLibrary(lib, 60)
    glosses = [c.gloss for _, c in syn.clips()]
    assert len(glosses) == 60 and len(set(glosses)) == 60 and glosses[50].endswith("~1")
    assert syn.load(glosses[55]).gloss == glosses[55] and syn.character == lib.character
    with pytest.raises(KeyError):
        syn.load("NO-SUCH-WORD")
