"""Wire parsers: golden bytes, damage counted, fuzzed streams never raise and resynchronise."""

import struct

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from core.capture.cyberglove import CyberGloveParser, encode_record as glove_record, record_length
from core.capture.dt5 import DataGlove5Parser, encode_packet
from core.capture.handmodel import GloveCalibration
from core.capture.fastrak import FastrakFormat, FastrakParser, encode_record as fastrak_record
from core.capture.flock import (FlockFormat, FlockParser, decode_word, encode_words, to_word,
                                POSITION_SCALE, QUAT_SCALE)

FUZZ = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# -- CyberGlove ----------------------------------------------------------------------------
def test_cyberglove_golden_record():
    raw = bytes(range(1, 23))
    data = b"S" + raw + b"\x01" + b"\x00"          # 22 sensors, status byte, terminator
    assert len(data) == record_length(22, True, False) == 25
    p = CyberGloveParser(22, status=True)
    assert p.feed(data) == []                      # held until the next byte shows where it ends
    (r,) = p.flush()                               # ... or the line goes quiet
    assert r.raw.tolist() == list(range(1, 23)) and r.status == 1
    np.testing.assert_allclose(GloveCalibration(22).normalised(r.raw)[[0, -1]], [0.0, 21 / 254])
    assert p.stats.records == 1 and p.stats.problems == 0


def test_cyberglove_22_without_status_is_24_bytes_and_18_with_timestamp():
    assert len(glove_record([5] * 22)) == 24
    p = CyberGloveParser(18, status=True, timestamp=True)
    rec = glove_record([7] * 18, b"G", status=3, timestamp=b"\x00\x01\x02\x03\x04")
    (r,) = p.feed(rec + b"S")
    assert r.timestamp == b"\x00\x01\x02\x03\x04" and r.status == 3 and len(r.raw) == 18


def test_cyberglove_error_reply_is_counted_not_a_record():
    p = CyberGloveParser(22, status=False)
    good = glove_record([9] * 22)
    out = p.feed(b"Seg\x00" + good + b"Ges\x00" + good)
    assert len(out) == 2
    assert p.stats.device_errors == {"glove unplugged": 1, "sampling too fast": 1}
    assert p.last_error == "sampling too fast"


def test_cyberglove_damage_is_rejected_and_counted():
    p = CyberGloveParser(22, status=True)
    recs = [glove_record([10 + i] * 22, status=1) for i in range(4)]
    dropped = recs[1][:5] + recs[1][6:]                 # one sensor byte lost
    inserted = recs[2][:9] + b"\x07" + recs[2][9:]      # one garbage byte
    junk = b"\xff\x13junk"     # no 00 in it: the record after it is lost as well
    # after damage a record needs the whole next record to confirm it (13 by 11); a record
    # followed by junk is lost (11: an inserted byte there is a shifted record), and junk
    # without 00 costs the record after it (10); the last one is released by flush (12)
    out = p.feed(recs[0] + dropped + inserted + recs[3] + recs[1] + junk + recs[0] + recs[3] + recs[2])
    out += p.flush()
    assert [r.raw[0] for r in out] == [10, 13, 13, 12]
    assert p.stats.bad_records >= 2 and p.stats.skipped_bytes > 0 and p.stats.resyncs >= 1


def test_cyberglove_rejects_value_255_and_undefined_status_bits():
    p = CyberGloveParser(22, status=True)
    bad_value = b"S" + bytes([255] + [3] * 21) + b"\x01\x00"
    bad_status = b"S" + bytes([3] * 22) + b"\x40\x00"
    assert p.feed(bad_value + bad_status) == []
    assert p.stats.reasons == {"sensor value 255": 1, "bad status byte": 1}


# -- FASTRAK ---------------------------------------------------------------------------------
def test_fastrak_binary_golden_32_bytes():
    fmt = FastrakFormat(binary=True, units="inch", items={1: (2, 11, 0)})
    data = b"01 " + struct.pack("<3f", 1.0, -2.0, 3.5) + struct.pack("<4f", 1, 0, 0, 0) + b" "
    assert len(data) == fmt.length(1) == 32
    (r,) = FastrakParser(fmt).feed(data)
    np.testing.assert_allclose(r.position, np.array([1.0, -2.0, 3.5]) * 0.0254)
    np.testing.assert_allclose(r.rotation, np.eye(3))


def test_fastrak_ascii_golden_48_bytes():
    fmt = FastrakFormat(binary=False, units="cm", items={2: (2, 0, 4, 1)})
    data = b"02 " + b"  12.34 -56.78   0.50" + b" " + b"  90.00   0.00   0.00" + b"\r\n"
    assert len(data) == fmt.length(2) == 48
    (r,) = FastrakParser(fmt).feed(data)
    assert r.station == 2
    np.testing.assert_allclose(r.position, [0.1234, -0.5678, 0.005])
    np.testing.assert_allclose(r.rotation @ [1, 0, 0], [0, 1, 0], atol=1e-12)  # azimuth 90


def test_fastrak_ascii_quaternion_fields_and_encoder_agree():
    fmt = FastrakFormat(binary=False, units="inch", items={1: (2, 0, 11, 1)})
    q = np.array([0.7071, 0.0, -0.7071, 0.0])
    rec = fastrak_record(fmt, 1, [1.5, -2.25, 10.0], quaternion=q)
    assert b" 0.7071" in rec and b"-0.7071" in rec
    (r,) = FastrakParser(fmt).feed(rec)
    np.testing.assert_allclose(r.quaternion, q)


def test_fastrak_rejects_broken_records():
    fmt = FastrakFormat(binary=True, units="cm", items={1: (2, 11, 1), 2: (2, 11, 1)})
    p = FastrakParser(fmt)
    good = fastrak_record(fmt, 1, [1, 2, 3], quaternion=[1, 0, 0, 0])
    not_unit = fastrak_record(fmt, 2, [1, 2, 3], quaternion=[0.5, 0, 0, 0])
    nan = fastrak_record(fmt, 2, [np.nan, 2, 3], quaternion=[1, 0, 0, 0])
    far = fastrak_record(fmt, 1, [1e6, 2, 3], quaternion=[1, 0, 0, 0])
    out = p.feed(not_unit + nan + far + good)
    assert len(out) == 1 and out[0].station == 1
    assert p.stats.reasons["quaternion not unit"] >= 1
    assert p.stats.reasons["non-finite value"] >= 1
    assert p.stats.reasons["position out of range"] >= 1


# -- Flock of Birds ----------------------------------------------------------------------------
def test_flock_word_codec_matches_the_reference_formula():
    for w in (0, 4, -4, 32764, -32768, 1234 * 4, -777 * 4):
        b = encode_words([w])
        assert b[0] & 0x80 and not b[1] & 0x80
        assert decode_word(b[0], b[1]) == w
    assert to_word(0.5, QUAT_SCALE) == 16384


def test_flock_group_record_and_phasing_resync():
    fmt = FlockFormat("quaternion", group=True, birds=(1, 2))
    words = [to_word(v, POSITION_SCALE) for v in (10.0, -5.0, 2.0)] + [32764, 0, 0, 0]
    r1, r2 = encode_words(words, 1), encode_words(words, 2)
    assert len(r1) == fmt.length == 15
    p = FlockParser(fmt)
    out = p.feed(r1[:6] + r2 + r1 + b"\x05\x06" + r2) + p.flush()
    assert [r.station for r in out] == [2, 2]     # the cut record and the one before junk are dropped
    np.testing.assert_allclose(out[0].position, np.array([10.0, -5.0, 2.0]) * 0.0254, atol=1e-4)
    assert p.stats.reasons == {"short record": 1, "stray bytes after record": 1}
    assert p.stats.skipped_bytes == 2 and p.stats.resyncs == 2


def test_flock_byte_inserted_inside_a_record_is_not_released():
    fmt = FlockFormat("angles")
    rec = encode_words([400, 800, 1200, 4000, 8000, 12000])
    p = FlockParser(fmt)
    out = p.feed(rec[:5] + b"\x11" + rec[5:] + rec) + p.flush()
    assert len(out) == 1 and p.stats.reasons["stray bytes after record"] == 1


# -- fuzzing ------------------------------------------------------------------------------------
def _damage(data, records, draw_ops):
    """Apply at most one drop or insertion per record; return bytes and the intact flags."""
    out, intact = bytearray(), []
    for rec, op in zip(records, draw_ops):
        kind, pos, junk = op
        pos = 1 + pos % (len(rec) - 1)
        if kind == "drop":
            out += rec[:pos] + rec[pos + 1:]
        elif kind == "insert":
            out += rec[:pos] + junk + rec[pos:]
        else:
            out += rec
        intact.append(kind == "keep")
    return bytes(out), intact


ops = st.lists(st.tuples(st.sampled_from(["keep", "keep", "drop", "insert"]),
                         st.integers(0, 1000), st.binary(min_size=1, max_size=8)),
               min_size=3, max_size=12)


def _chunks(data, cuts):
    cuts = sorted({c % (len(data) + 1) for c in cuts})
    return [data[a:b] for a, b in zip([0] + cuts, cuts + [len(data)])]


@FUZZ
@given(noise=st.binary(max_size=400), cuts=st.lists(st.integers(0, 10_000), max_size=8))
def test_parsers_never_raise_on_garbage(noise, cuts):
    parsers = [CyberGloveParser(22, True, True), CyberGloveParser(18, False, False),
               FastrakParser(FastrakFormat(True, "cm", {1: (2, 11, 1), 2: (2, 4, 0)})),
               FastrakParser(FastrakFormat(False, "inch", {1: (2, 0, 11, 1)})),
               FlockParser(FlockFormat("quaternion", True, (1, 2, 3))),
               FlockParser(FlockFormat("angles")), DataGlove5Parser(),
               DataGlove5Parser(trailer=True, checksum=True)]
    for p in parsers:
        for c in _chunks(noise, cuts):
            for r in p.feed(c):
                assert np.all(np.isfinite(r.rotation))
        if hasattr(p, "flush"):
            p.flush()
        assert p.stats.bytes == len(noise)


@FUZZ
@given(ops=ops, seed=st.integers(0, 2**16), cuts=st.lists(st.integers(0, 10_000), max_size=6))
@example(ops=[("drop", 215, b"\x00"), ("keep", 0, b"\x00"), ("keep", 0, b"\x00"),
              ("drop", 0, b"\x00")], seed=0, cuts=[])   # the record after a lost one, then damage
def test_cyberglove_fuzzed_stream_yields_only_true_records(ops, seed, cuts):
    rng = np.random.default_rng(seed)
    recs = [glove_record(rng.integers(1, 255, 22), status=1) for _ in ops]
    data, intact = _damage(b"", recs, ops)
    data += glove_record([200] * 22, status=1) * 2   # intact records close the stream
    p = CyberGloveParser(22, status=True)
    out = [r for c in _chunks(data, cuts) for r in p.feed(c)] + p.flush()
    originals = {r[1:23] for r in recs} | {bytes([200] * 22)}
    assert all(bytes(r.raw) in originals for r in out)
    # every intact record is found again unless the record before it lost its terminator,
    # or the record before it was not found (the parser is then out of step, so the next
    # record must confirm it) and the next one is damaged too
    got = {bytes(r.raw) for r in out}
    expected = []
    for i, rec in enumerate(recs):
        lost_terminator = i > 0 and ops[i - 1][0] == "drop" and 1 + ops[i - 1][1] % 24 == 24
        confirmed = i == 0 or expected[i - 1] or i + 1 == len(recs) or intact[i + 1]
        expected.append(intact[i] and not lost_terminator and confirmed)
        if expected[i]:
            assert rec[1:23] in got
    if not all(intact):
        assert p.stats.problems > 0


@FUZZ
@given(ops=ops, seed=st.integers(0, 2**16), binary=st.booleans())
def test_fastrak_fuzzed_stream_yields_only_true_records(ops, seed, binary):
    rng = np.random.default_rng(seed)
    items = (2, 11, 1) if binary else (2, 0, 11, 1)
    fmt = FastrakFormat(binary, "cm", {1: items, 2: items, 3: items})
    truth, recs = [], []
    for k in range(len(ops)):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        pos = rng.uniform(-150, 150, 3)
        rec = fastrak_record(fmt, 1 + k % 3, pos, quaternion=q)
        recs.append(rec)
        truth.append(FastrakParser(fmt).feed(rec)[0])
    data, intact = _damage(b"", recs, ops)
    p = FastrakParser(fmt)
    out = p.feed(data)
    for r in out:
        assert any(r.station == t.station and np.array_equal(r.position, t.position)
                   and np.array_equal(r.quaternion, t.quaternion) for t in truth)
    found = sum(any(np.array_equal(r.quaternion, t.quaternion) for r in out)
                for t, ok in zip(truth, intact) if ok)
    assert found == sum(intact)


@FUZZ
@given(ops=ops, seed=st.integers(0, 2**16), record=st.sampled_from(["quaternion", "angles"]),
       phasing_junk=st.booleans())
def test_flock_fuzzed_stream_resyncs_and_yields_only_true_records(ops, seed, record, phasing_junk):
    rng = np.random.default_rng(seed)
    fmt = FlockFormat(record, group=True, birds=(1, 2, 3))
    truth, recs = [], []
    for k in range(len(ops)):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        if record == "quaternion":
            w = [to_word(v, QUAT_SCALE) for v in q]
        else:
            w = [int(v) * 4 for v in rng.integers(-8000, 8000, 3)]
            w[1] = int(rng.integers(-4000, 4000)) * 4
        words = [int(v) * 4 for v in rng.integers(-8000, 8000, 3)] + w
        rec = encode_words(words, 1 + k % 3)
        recs.append(rec)
        p0 = FlockParser(fmt)
        truth.append((p0.feed(rec) + p0.flush())[0])
    if not phasing_junk:   # junk without the phasing bit can never pass as a record
        ops = [(kind, pos, bytes(b & 0x7F for b in junk)) for kind, pos, junk in ops]
    data, intact = _damage(b"", recs, ops)
    p = FlockParser(fmt)
    out = p.feed(data) + p.flush()

    def same(r, t):
        return (r.station == t.station and np.array_equal(r.position, t.position)
                and np.array_equal(r.rotation, t.rotation))
    wrong = [r for r in out if not any(same(r, t) for t in truth)]
    if phasing_junk:
        # a junk byte with the phasing bit can complete a damaged record to the right
        # length (the protocol has no checksum): at most one such record per glitch
        assert len(wrong) <= sum(1 for ok in intact if not ok)
    else:
        assert wrong == []
    # an undamaged record is found again unless the one before it ended in junk
    for i, t in enumerate(truth):
        if intact[i] and (i == 0 or intact[i - 1]):
            assert any(same(r, t) for r in out)


# -- 5DT Data Glove 5 ----------------------------------------------------------------------------
def test_dt5_golden_packet_with_and_without_trailer():
    pkt = bytes([0x80, 0, 64, 128, 192, 255, 51, 204]) + bytes([(64 + 128 + 192 + 255 + 51 + 204) & 0xFF])
    assert encode_packet([0, 64, 128, 192, 255], 51, 204) == pkt and len(pkt) == 9
    p = DataGlove5Parser(checksum=True)
    assert p.feed(pkt) == [] and len(p.flush()) == 1          # the last one waits for the idle line
    (r,) = DataGlove5Parser().feed(pkt + pkt)
    assert r.raw.tolist() == [0, 64, 128, 192, 255] and r.tilt == pytest.approx((36.0, 144.0))
    stream = pkt + b"\x55" + pkt + b"\x40" + pkt + b"\x33" + pkt + b"\x01"
    p = DataGlove5Parser(trailer=True, checksum=True)
    # with the checksum a packet waits for the next one to pass too: the second one is
    # refused because the third has a bad trailer, the fourth (after damage) waits for two more
    assert [r.raw.tolist() for r in p.feed(stream) + p.flush()] == [[0, 64, 128, 192, 255]]
    assert p.stats.reasons["bad trailer byte"] == 1 and p.stats.reasons["next packet not valid"] == 1
    # without a checksum a sensor byte 0x80 can pass for a header after damage: the
    # protocol's limit (docs/capture.md), which checksum=True closes for the emulator
    fooled = DataGlove5Parser(trailer=True).feed(stream)
    assert any(r.raw.tolist() != [0, 64, 128, 192, 255] for r in fooled)


@FUZZ
@given(ops=ops, seed=st.integers(0, 2**16), trailer=st.booleans())
def test_dt5_fuzzed_stream_with_checksum_yields_only_true_records(ops, seed, trailer):
    rng = np.random.default_rng(seed)
    recs = [encode_packet(rng.integers(0, 256, 5), *rng.integers(0, 256, 2),
                          trailer=0x55 if trailer else None) for _ in ops]
    data, intact = _damage(b"", recs, ops)
    p = DataGlove5Parser(trailer=trailer, checksum=True)
    out = p.feed(data) + p.flush()
    originals = {r[1:6] for r in recs}
    assert all(bytes(r.raw) in originals for r in out)
    got = [bytes(r.raw) for r in out]
    # an undamaged packet after an undamaged one and before two undamaged ones is always
    # found (after damage a packet needs the next two to pass their checksums)
    for i, rec in enumerate(recs[:-2]):
        if all(intact[max(i - 1, 0):i + 3]):
            assert rec[1:6] in got
    unchecked = DataGlove5Parser(trailer=trailer)           # VRPN's way: never raises either
    unchecked.feed(data)
    unchecked.flush()
