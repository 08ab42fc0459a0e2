"""Counters kept by every byte-stream parser (shown in the UI and saved with a take)."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field


@dataclass
class StreamStats:
    """What a parser saw on the wire.

    ``records`` valid records yielded; ``bytes`` bytes fed; ``skipped_bytes``
    bytes thrown away while looking for a record start; ``bad_records``
    candidate records rejected (wrong terminator, value out of range, ...),
    with the reasons counted in ``reasons``; ``resyncs`` times the parser lost
    and found the record boundary again; ``device_errors`` error replies sent
    by the device (e.g. CyberGlove ``e g``), by code.
    """

    records: int = 0
    bytes: int = 0
    skipped_bytes: int = 0
    bad_records: int = 0
    resyncs: int = 0
    reasons: Counter = field(default_factory=Counter)
    device_errors: Counter = field(default_factory=Counter)

    def reject(self, reason: str) -> None:
        """Count one rejected candidate record."""
        self.bad_records += 1
        self.reasons[reason] += 1

    @property
    def problems(self) -> int:
        """Everything that was not a clean record: bad records, skipped bytes, errors."""
        return self.bad_records + self.skipped_bytes + sum(self.device_errors.values())

    def to_dict(self) -> dict:
        return {"records": self.records, "bytes": self.bytes,
                "skipped_bytes": self.skipped_bytes, "bad_records": self.bad_records,
                "resyncs": self.resyncs, "reasons": dict(self.reasons),
                "device_errors": dict(self.device_errors)}

    def summary(self) -> str:
        """One line for a status bar or a log."""
        s = (f"{self.records} records, {self.bad_records} bad, {self.skipped_bytes} bytes skipped, "
             f"{self.resyncs} resyncs")
        if self.device_errors:
            s += ", device errors " + ", ".join(f"{k}x{v}" for k, v in sorted(self.device_errors.items()))
        return s


def combine(stats) -> StreamStats:
    """Sum several :class:`StreamStats` (one per connection of a device)."""
    out = StreamStats()
    for s in stats:
        out.records += s.records
        out.bytes += s.bytes
        out.skipped_bytes += s.skipped_bytes
        out.bad_records += s.bad_records
        out.resyncs += s.resyncs
        out.reasons.update(s.reasons)
        out.device_errors.update(s.device_errors)
    return out
