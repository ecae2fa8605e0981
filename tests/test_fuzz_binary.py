"""Fuzz of the binary profile path (issue #11 part B): mutated binaries of the conformance
kit (``../shared/iccmax-conformance/binary/**/*.icc`` beside the checkout, those up to 40 KB) and the ICC.1
profiles of tests.test_icc1 go through decode, ``validate`` and a few pixels of ``apply``.
Allowed outcomes: decoded, refused with an AppearError, findings; never another exception,
a case slower than ``SLOW_S``, or a traced allocation above ``MAX_PEAK_BYTES``.

Mutations know the format: header fields, tag-table entries (offsets, sizes, signatures),
32/16/8-bit fields inside tags (counts, offsets, channel numbers), type signatures swapped
for other known ones, spans deleted / duplicated, truncation, byte flips. Seeded; the CI
default is 2,000 cases (about 30 s on a quiet machine); ``make fuzz`` sets
``APPEAR_FUZZ_CASES`` (e.g. 100000). What it found and what was fixed: docs/binary.md.
"""

from __future__ import annotations

import os
import random
import signal
import struct
import time
import tracemalloc
import traceback

import numpy as np

from appear_cli.errors import AppearError
from tests.conftest import shared_path

CASES = int(os.environ.get("APPEAR_FUZZ_CASES") or 2000)
SEED = int(os.environ.get("APPEAR_FUZZ_SEED") or 11)
SLOW_S = 20.0
MAX_PEAK_BYTES = 512 << 20
MAX_SEED_BYTES = 40_000
#: every k-th case runs under tracemalloc (it slows the interpreter down)
TRACE_EVERY = 10

HOSTILE_U32 = [0, 1, 2, 3, 4, 0x7F, 0x80, 0xFF, 0x100, 0xFFFF, 0x10000, 0x7FFFFFFF,
               0x80000000, 0xFFFFFFFE, 0xFFFFFFFF]
SIGNATURES = [b"mft1", b"mft2", b"mAB ", b"mBA ", b"curv", b"para", b"mpet", b"calc",
              b"cvst", b"clut", b"matf", b"XYZ ", b"mluc", b"text", b"sf32", b"tary",
              b"tstr", b"svcn", b"sig ", b"desc", b"gbd ", b"xclt", b"tint", b"emtx",
              b"RGB ", b"CMYK", b"Lab ", b"XYZ ", b"GRAY", b"mntr", b"prtr", b"scnr",
              b"abst", b"link", b"nmcl", b"spac", b"mid ", b"mvis", b"\x00\x00\x00\x00"]


def _seeds() -> list[bytes]:
    from tests.test_icc1 import cmyk_profile_bytes

    folder = shared_path("iccmax-conformance", "binary")
    files = sorted(p for p in folder.rglob("*.icc") if p.stat().st_size <= MAX_SEED_BYTES)
    seeds = [p.read_bytes() for p in files]
    seeds += [cmyk_profile_bytes(k) for k in ("lut8Type", "lut16Type", "lutAtoBType")]
    try:
        from PIL import ImageCms

        seeds += [ImageCms.ImageCmsProfile(ImageCms.createProfile(n)).tobytes()
                  for n in ("sRGB", "LAB", "XYZ")]
    except ImportError:  # pragma: no cover - Pillow is a test dependency
        pass
    return seeds


def _tags(data: bytes) -> list[tuple[int, int, int]]:
    """(entry position, offset, size) of the tag table entries that fit in ``data``."""
    if len(data) < 132:
        return []
    (n,) = struct.unpack_from(">I", data, 128)
    out = []
    for i in range(min(n, (len(data) - 132) // 12, 200)):
        pos = 132 + 12 * i
        _, off, size = struct.unpack_from(">4sII", data, pos)
        out.append((pos, off, size))
    return out


def _put(data: bytearray, pos: int, value: bytes) -> None:
    if 0 <= pos and pos + len(value) <= len(data):
        data[pos:pos + len(value)] = value


def mutate(data: bytes, rng: random.Random) -> bytes:
    """One to three structure-aware mutations of a binary profile."""
    d = bytearray(data)
    for _ in range(rng.randint(1, 3)):
        tags = _tags(bytes(d))
        op = rng.randrange(10)
        if op == 0 and d:                                   # flip a byte
            d[rng.randrange(len(d))] = rng.randrange(256)
        elif op == 1 and tags:                              # a tag-table offset or size
            pos, off, size = rng.choice(tags)
            field = rng.choice((4, 8))
            value = rng.choice(HOSTILE_U32 + [off + rng.randint(-8, 8), size * 2, len(d),
                                              len(d) - 4, 128, 132])
            _put(d, pos + field, struct.pack(">I", value & 0xFFFFFFFF))
        elif op == 2 and tags:                              # a tag's type signature
            pos, off, size = rng.choice(tags)
            _put(d, off, rng.choice(SIGNATURES))
        elif op == 3 and tags:                              # a 32/16/8-bit field inside a tag
            pos, off, size = rng.choice(tags)
            at = off + rng.randrange(max(1, min(size, 256)))
            width = rng.choice((1, 2, 4))
            value = rng.choice(HOSTILE_U32 + [rng.randrange(1 << (8 * width))])
            _put(d, at, (value & ((1 << (8 * width)) - 1)).to_bytes(width, "big"))
        elif op == 4:                                       # a header field
            at = rng.choice((0, 8, 12, 16, 20, 64, 68, 128))
            value = rng.choice(SIGNATURES + [struct.pack(">I", v) for v in HOSTILE_U32])
            _put(d, at, value)
        elif op == 5 and d:                                 # truncate
            d = d[:rng.randrange(len(d))]
        elif op == 6 and d:                                 # delete a span
            i = rng.randrange(len(d))
            del d[i:i + rng.randint(1, 64)]
        elif op == 7 and d:                                 # duplicate a span
            i = rng.randrange(len(d))
            j = min(len(d), i + rng.randint(1, 256))
            d[j:j] = d[i:j] * rng.randint(1, 3)
        elif op == 8 and tags:                              # two tags swap their data
            (p1, o1, s1), (p2, o2, s2) = rng.choice(tags), rng.choice(tags)
            _put(d, p1 + 4, struct.pack(">II", o2, s2))
            _put(d, p2 + 4, struct.pack(">II", o1, s1))
        elif op == 9 and len(d) >= 132:                     # the tag count
            _put(d, 128, struct.pack(">I", rng.choice(HOSTILE_U32 + [len(tags) + 1])))
    return bytes(d)


def _apply(profile, rng: random.Random) -> None:
    """A few pixels through the profile's input (else output) transform."""
    from appear_cli.iccmax.cmm.chain import Chain, Link

    chain = None
    for first_input in (True, False):
        try:
            chain = Chain([Link(profile, None)], first_input=first_input)
            break
        except AppearError:
            continue
    if chain is None or not 0 < chain.n_in <= 4096:
        return
    x = np.array([[rng.random() for _ in range(chain.n_in)] for _ in range(3)])
    chain.run(x, "icEncodeUnitFloat", "icEncodeFloat")


class _Slow(Exception):
    pass


def _alarm(signum, frame):
    raise _Slow()


def _one(data: bytes, k: int, rng: random.Random) -> str:
    """decode, validate, apply; returns the outcome ('refused', 'findings', 'ran')."""
    from appear_cli.iccmax import binary
    from appear_cli.iccmax.validate import validate_bytes

    try:
        binary.decode(data, f"case{k}.icc")
    except AppearError:
        pass
    report = validate_bytes(data, f"case{k}.icc")
    if report.profile is None or report.unreadable:
        return "refused"
    try:
        _apply(report.profile, rng)
    except AppearError:
        return "findings"
    return "ran"


def test_fuzz_binary_profiles():
    seeds = _seeds()
    assert len(seeds) >= 100
    rng = random.Random(SEED)
    outcomes: dict[str, int] = {}
    failures = []
    failing: dict[int, bytes] = {}
    slowest = 0.0
    old = signal.signal(signal.SIGALRM, _alarm)
    try:
        for k in range(CASES):
            data = seeds[k] if k < len(seeds) else mutate(rng.choice(seeds), rng)
            traced = k % TRACE_EVERY == 0
            if traced:
                tracemalloc.start()
            t0 = time.perf_counter()
            signal.alarm(int(SLOW_S) + 1)
            try:
                outcome = _one(data, k, rng)
                outcomes[outcome] = outcomes.get(outcome, 0) + 1
            except _Slow:
                failures.append((k, f"slower than {SLOW_S} s", data[:64]))
                failing[k] = data
            except Exception:                      # a traceback for the user
                failures.append((k, traceback.format_exc(limit=-6), data[:64]))
                failing[k] = data
            finally:
                signal.alarm(0)
                took = time.perf_counter() - t0
                slowest = max(slowest, took)
                if traced:
                    peak = tracemalloc.get_traced_memory()[1]
                    tracemalloc.stop()
                    if peak > MAX_PEAK_BYTES:
                        failures.append((k, f"allocated {peak} bytes", data[:64]))
            if k < len(seeds):
                assert outcome != "refused", f"seed {k} does not load"
    finally:
        signal.signal(signal.SIGALRM, old)
    dump = os.environ.get("APPEAR_FUZZ_DUMP")     # a folder: failing cases saved there
    if dump:
        for k, data in failing.items():
            with open(os.path.join(dump, f"case{k}.icc"), "wb") as fh:
                fh.write(data)
    summary = f"{CASES} cases: {outcomes}, slowest {slowest:.2f} s, {len(failures)} failures"
    print(summary)
    assert not failures, summary + "\n" + "\n".join(
        f"--- case {k}: {head!r}\n{tb}" for k, tb, head in failures[:3])
    # the mutations reach every stage
    assert outcomes.get("refused", 0) > CASES // 20 and outcomes.get("ran", 0) > CASES // 20


def test_every_truncation_of_a_small_profile():
    """The kit's smallest binary cut at every length: validate reports it (unreadable, or
    invalid with the header's size field named), apply refuses it with an AppearError."""
    from appear_cli.iccmax.profile import load_profile
    from appear_cli.iccmax.validate import validate_bytes

    folder = shared_path("iccmax-conformance", "binary")
    small = min(folder.rglob("*.icc"), key=lambda p: p.stat().st_size)
    data = small.read_bytes()
    assert validate_bytes(data, small.name).verdict in ("valid", "warnings")
    for n in range(len(data)):
        report = validate_bytes(data[:n], "cut.icc")
        assert report.verdict in ("unreadable", "invalid"), n
        if n >= 128:
            assert any(f.check == "header.size" for f in report.findings), n
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        for n in (0, 40, 127, 128, 131, 140, len(data) // 2, len(data) - 1):
            path = Path(d) / "cut.icc"
            path.write_bytes(data[:n])
            try:
                load_profile(path)
            except AppearError as exc:
                assert str(path) in str(exc)
            else:
                raise AssertionError(f"a profile cut to {n} bytes loaded")
