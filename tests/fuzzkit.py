"""A small seeded mutation fuzzer for the readers (tests/test_fuzz_readers.py).

Each case mutates a seed input (byte flips, spans deleted / duplicated / truncated, numbers
and attribute values swapped for hostile ones: 1e308, NaN, 100,000 digits, deep brackets,
NUL bytes...), hands it to a reader and sorts the outcome: read, refused with an
:class:`AppearError`, or a *failure* (any other exception, i.e. a traceback for the user,
or a case slower than ``slow_s``). The case count comes from ``APPEAR_FUZZ_CASES``
(``make fuzz``: 25,000 per reader group, 10^5 in all), else the CI default.
"""

from __future__ import annotations

import os
import random
import re
import time
import traceback
from dataclasses import dataclass, field

from appear_cli.errors import AppearError

HOSTILE = [
    b"1e308", b"-1e308", b"1e309", b"nan", b"NaN", b"-inf", b"Infinity", b"0", b"-0", b"-1",
    b"65535", b"65536", b"4294967296", b"1e-320", b"9" * 5000, b"1." + b"3" * 100_000,
    b"[" * 3000, b"{" * 3000, b"\x00", b"\xff\xfe\xfd", b'"', b"''", b"\n\n", b"\r",
    b"\t", b";", b",", b"#", b"%", b"abc", b"\xc3\xa9", b"\xd9\xa1", b"x" * 70_000,
    b"BEGIN_DATA", b"END_DATA", b"BEGIN_DATA_FORMAT", b"END_DATA_FORMAT", b"<", b">",
    b"&lt;", b"</a>", b"255", b"256", b"1048577", b"2.5", b"true",
]

_NUMBER = re.compile(rb"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")
_ATTRIBUTE = re.compile(rb'"[^"\n]{0,80}"')


def cases_for(default: int) -> int:
    """Cases per reader group: ``APPEAR_FUZZ_CASES`` when set (make fuzz), else ``default``."""
    value = os.environ.get("APPEAR_FUZZ_CASES")
    return int(value) if value else default


def mutate(data: bytes, rng: random.Random) -> bytes:
    """One to three random mutations of ``data``."""
    for _ in range(rng.randint(1, 3)):
        op = rng.randrange(9)
        n = len(data)
        if op == 0 and n:                                   # flip a byte
            i = rng.randrange(n)
            data = data[:i] + bytes([rng.randrange(256)]) + data[i + 1:]
        elif op == 1 and n:                                 # delete a span
            i = rng.randrange(n)
            data = data[:i] + data[i + rng.randint(1, 64):]
        elif op == 2 and n:                                 # duplicate a span
            i = rng.randrange(n)
            j = min(n, i + rng.randint(1, 256))
            data = data[:j] + data[i:j] * rng.randint(1, 4) + data[j:]
        elif op == 3 and n:                                 # truncate
            data = data[:rng.randrange(n)]
        elif op in (4, 5):                                  # a number becomes hostile
            hits = list(_NUMBER.finditer(data))
            if hits:
                m = rng.choice(hits)
                data = data[:m.start()] + rng.choice(HOSTILE) + data[m.end():]
        elif op == 6:                                       # an attribute value becomes hostile
            hits = list(_ATTRIBUTE.finditer(data))
            if hits:
                m = rng.choice(hits)
                data = data[:m.start()] + b'"' + rng.choice(HOSTILE) + b'"' + data[m.end():]
        elif op == 7:                                       # insert a hostile token
            i = rng.randrange(n + 1)
            data = data[:i] + rng.choice(HOSTILE) + data[i:]
        else:                                               # swap two lines
            lines = data.split(b"\n")
            if len(lines) > 2:
                a, b = rng.randrange(len(lines)), rng.randrange(len(lines))
                lines[a], lines[b] = lines[b], lines[a]
                data = b"\n".join(lines)
    return data


@dataclass
class Tally:
    """Outcomes of a fuzz run."""

    name: str
    read: int = 0
    refused: int = 0
    failures: list = field(default_factory=list)
    slowest_s: float = 0.0

    @property
    def cases(self) -> int:
        return self.read + self.refused + len(self.failures)

    def summary(self) -> str:
        return (f"{self.name}: {self.cases} cases, {self.read} read, {self.refused} refused "
                f"(AppearError), {len(self.failures)} failures, slowest {self.slowest_s:.2f} s")


def run(name: str, seeds: list[bytes], reader, cases: int, seed: int = 2026,
        slow_s: float = 10.0) -> Tally:
    """Run ``cases`` mutated seeds through ``reader(data: bytes)``; see the module docstring."""
    rng = random.Random(seed)
    tally = Tally(name)
    for k in range(cases):
        data = mutate(rng.choice(seeds), rng) if k >= len(seeds) else seeds[k]
        t0 = time.perf_counter()
        try:
            reader(data)
            tally.read += 1
        except AppearError:
            tally.refused += 1
        except Exception:                                  # a traceback for the user
            tally.failures.append((k, data[:300], "".join(traceback.format_exc().splitlines(True)[-14:])))
        took = time.perf_counter() - t0
        tally.slowest_s = max(tally.slowest_s, took)
        if took > slow_s:
            tally.failures.append((k, data[:300], f"slow: {took:.1f} s"))
    return tally


def report(tally: Tally) -> str:
    """The summary plus the first failures (for an assertion message)."""
    lines = [tally.summary()]
    for k, data, tb in tally.failures[:3]:
        lines.append(f"--- case {k}: {data!r}\n{tb}")
    return "\n".join(lines)
