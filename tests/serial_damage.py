"""Damaged serial streams for the CyberGlove and 5DT parsers: generate, parse, count wrong records.

Used by tests/test_fuzz.py and to measure the numbers in docs/capture.md::

    PYTHONPATH=. python tests/serial_damage.py 5000
"""

from __future__ import annotations

import sys

import numpy as np

from core.capture.cyberglove import CyberGloveParser, encode_record
from core.capture.dt5 import DataGlove5Parser, encode_packet


def _damage(rng, recs: list, edits: int) -> bytes:
    """Concatenate ``recs``, with one dropped or inserted byte (random place and value)
    in each of ``edits`` different records.  (Two edits inside one record can give a
    record of the right length with wrong values, which no framing can tell without
    a checksum; that case is left out.)"""
    hit = set(rng.choice(len(recs), size=min(edits, len(recs)), replace=False).tolist())
    out = bytearray()
    for k, rec in enumerate(recs):
        rec = bytearray(rec)
        if k in hit:
            if rng.random() < 0.5:
                del rec[int(rng.integers(0, len(rec)))]
            else:
                i = int(rng.integers(0, len(rec) + 1))
                rec[i:i] = bytes([int(rng.integers(0, 256))])
        out += rec
    return bytes(out)


def _chunks(rng, data: bytes) -> list:
    cuts = sorted(set(rng.integers(0, len(data) + 1, int(rng.integers(0, 6))).tolist()))
    return [data[a:b] for a, b in zip([0] + cuts, cuts + [len(data)])]


def cyberglove_stream(rng, n=10, edits=1, sensors=22, timestamp=True):
    """(damaged bytes, set of true (raw, timestamp, status) tuples)."""
    truth, recs = set(), []
    for _ in range(n):
        raw = rng.integers(1, 255, sensors)
        ts = bytes(int(v) for v in rng.choice([0, 0, 1, 2, 0x53, 0x47, 200, 255], TIMESTAMP)) if timestamp else None
        st = int(rng.integers(0, 8))
        recs.append(encode_record(raw, status=st, timestamp=ts))
        truth.add((bytes(raw.astype(np.uint8)), ts, st))
    return _damage(rng, recs, edits), truth


TIMESTAMP = 5


def count_cyberglove(streams: int, seed: int = 0, edits: int = 1, timestamp: bool = True) -> dict:
    """Parse ``streams`` damaged CyberGlove streams; count records that are not true ones."""
    rng = np.random.default_rng(seed)
    wrong = records = 0
    for _ in range(streams):
        data, truth = cyberglove_stream(rng, edits=edits, timestamp=timestamp)
        p = CyberGloveParser(22, status=True, timestamp=timestamp)
        for c in _chunks(rng, data):
            for r in p.feed(c):
                records += 1
                wrong += (bytes(r.raw), r.timestamp, r.status) not in truth
    return {"streams": streams, "records": records, "wrong": wrong}


def dt5_stream(rng, n=10, edits=1, trailer=False):
    truth, recs = set(), []
    for _ in range(n):
        raw = rng.integers(0, 256, 5)
        raw[rng.random(5) < 0.2] = 0x80      # sensor readings that look like a header
        pitch, roll = (int(v) for v in rng.integers(0, 256, 2))
        recs.append(encode_packet(raw, pitch, roll, 0x55 if trailer else None))
        truth.add((bytes(raw.astype(np.uint8)), pitch, roll))
    return _damage(rng, recs, edits), truth


def count_dt5(streams: int, seed: int = 0, edits: int = 1, checksum: bool = True,
              trailer: bool = False) -> dict:
    """Parse ``streams`` damaged 5DT streams (flushed at the end); count wrong packets."""
    rng = np.random.default_rng(seed)
    wrong = records = 0
    for _ in range(streams):
        data, truth = dt5_stream(rng, edits=edits, trailer=trailer)
        p = DataGlove5Parser(trailer=trailer, checksum=checksum)
        out = [r for c in _chunks(rng, data) for r in p.feed(c)] + p.flush()
        for r in out:
            records += 1
            key = (bytes(r.raw), int(round(r.tilt[0] * 255 / 180)), int(round(r.tilt[1] * 255 / 180)))
            wrong += key not in truth
    return {"streams": streams, "records": records, "wrong": wrong}


if __name__ == "__main__":  # pragma: no cover
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
    for edits in (1, 3):
        print("cyberglove timestamp", edits, count_cyberglove(n, 1, edits))
        print("cyberglove no timestamp", edits, count_cyberglove(n, 2, edits, timestamp=False))
        print("5dt checksum", edits, count_dt5(n, 3, edits))
        print("5dt checksum+trailer", edits, count_dt5(n, 4, edits, trailer=True))
        print("5dt no checksum", edits, count_dt5(n, 5, edits, checksum=False))
