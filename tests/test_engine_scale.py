"""Engine at scale: batches streamed clip by clip in bounded memory."""

import numpy as np
import pytest

from core.model.library import bundled_library
from core.retarget import RetargetSettings, retarget_batch, retarget_batch_iter
from core.retarget.pipeline import retarget_batch_iter as pipeline_iter


@pytest.fixture(scope="module")
def clips():
    lib = bundled_library()
    return [lib.load(g) for g in ("EYE", "CLAP", "HEART", "CHIN", "HELLO", "THINK")]


def test_streamed_batch_equals_the_list_form(clips):
    want = retarget_batch(clips, "Joe", "Lili")
    got = list(retarget_batch_iter(iter(clips), "Joe", "Lili"))
    assert [r.clip.gloss for r in got] == [c.gloss for c in clips]
    for a, b in zip(want, got):
        np.testing.assert_array_equal(b.clip.dof, a.clip.dof)
        np.testing.assert_array_equal(b.diagnostics["r"]["key_error"], a.diagnostics["r"]["key_error"])


def test_clips_are_read_one_block_ahead_of_the_results(clips):
    """A generator of clips is consumed block by block, not all at once."""
    pulled = []

    def source():
        for c in clips:
            pulled.append(c.gloss)
            yield c

    block = clips[0].n_frames + clips[1].n_frames      # the first two clips make a block
    it = pipeline_iter(source(), "Joe", "Susan", RetargetSettings(), block_frames=block)
    first, res = next(it)
    assert first.gloss == "EYE" and res.clip.n_frames == first.n_frames
    assert pulled == ["EYE", "CLAP", "HEART"]           # the block and the clip that closed it
    rest = [c.gloss for c, _ in it]
    assert rest == ["CLAP", "HEART", "CHIN", "HELLO", "THINK"]
