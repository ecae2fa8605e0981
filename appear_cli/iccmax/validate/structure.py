"""Structural checks of a binary profile on its bytes, before (and whatever) the reader makes
of it: the header's size field, 'acsp', version bytes, reserved bytes, the tag table (count,
offsets and sizes inside the file, 4-byte alignment, overlaps other than shared tags,
duplicate signatures, each tag's type signature and reserved field) and the profile ID
(ICC.1:2010 7.2.18: MD5 of the profile with the flags, rendering intent and ID fields zeroed).

Nothing here raises on bad bytes: every problem becomes a finding, so a file the reader
refuses still gets a full report.
"""

from __future__ import annotations

import hashlib
import struct

HEADER_BYTES = 128
TAG_ENTRY_BYTES = 12
#: Header byte ranges zeroed for the profile ID (flags, rendering intent, the ID itself).
ID_ZEROED = ((44, 48), (64, 68), (84, 100))


def is_binary_profile(data: bytes) -> bool:
    """True when ``data`` starts with an ICC header (the 'acsp' signature at byte 36).

    Parameters
    ----------
    data : bytes
        The file's bytes (or its first 40).

    Returns
    -------
    bool
    """
    return len(data) >= 40 and data[36:40] == b"acsp"


def profile_id(data: bytes) -> bytes:
    """The MD5 profile ID of ``data`` (its header's size field worth of bytes).

    Parameters
    ----------
    data : bytes
        The whole profile; the fields of :data:`ID_ZEROED` are zeroed before hashing.

    Returns
    -------
    bytes
        16 bytes.
    """
    buf = bytearray(data)
    for a, b in ID_ZEROED:
        buf[a:b] = bytes(b - a)
    return hashlib.md5(bytes(buf)).digest()


def _sig(raw: bytes) -> str:
    return raw.decode("latin-1")


def version_of(data: bytes) -> float:
    """The header's version as major.minor (e.g. 4.3, 5.0).

    Parameters
    ----------
    data : bytes
        A binary profile, at least its header's first 10 bytes.

    Returns
    -------
    float
    """
    return data[8] + (data[9] >> 4) / 10 + (data[9] & 15) / 100


def check_structure(data: bytes, report) -> list[tuple[str, int, int]]:
    """Add the structural findings of ``data`` to ``report``.

    Parameters
    ----------
    data : bytes
        A binary profile (at least its 128-byte header).
    report : Report
        Where the findings go.

    Returns
    -------
    list of tuple
        The tag table entries ``(signature, offset, size)`` that lie inside the file.
    """
    n = len(data)
    (size,) = struct.unpack_from(">I", data, 0)
    version = version_of(data)
    if size != n:
        if size > n:
            report.error("header.size", f"the header says {size} bytes, the file has {n} "
                                        "(truncated)")
        else:
            report.warning("header.size", f"the header says {size} bytes, the file has {n} "
                                          f"({n - size} trailing bytes ignored)")
    if version >= 4.2 and size % 4:
        report.error("header.size", f"profile size {size} is not a multiple of 4 (ICC.1 "
                                    "7.2.2 from version 4.2)")
    if version < 5 and (data[10] or data[11]):
        # version 5 keeps the profile sub-class version in bytes 10-11
        report.warning("header.version", f"version bytes {data[8:12].hex()} have a non-zero "
                                         "reserved part")
    reserved = 100 if version < 5 else 124  # ICC.2 puts the spectral PCS ... sub-class there
    if any(data[reserved:128]):
        report.error("header.reserved", f"header bytes {reserved}-127 must be zero")
    end = min(size, n)
    entries = _check_table(data, end, report)
    _check_id(data, size, n, report)
    return entries


def _check_table(data: bytes, end: int, report) -> list[tuple[str, int, int]]:
    if end < HEADER_BYTES + 4:
        report.error("tags.table", "no tag count after the 128-byte header")
        return []
    (count,) = struct.unpack_from(">I", data, HEADER_BYTES)
    table_end = HEADER_BYTES + 4 + TAG_ENTRY_BYTES * count
    if count == 0:
        report.error("tags.table", "the tag table is empty")
        return []
    if table_end > end:
        report.error("tags.table", f"{count} tag entries need {table_end} bytes, the profile "
                                   f"has {end}")
        count = max(0, (end - HEADER_BYTES - 4) // TAG_ENTRY_BYTES)
        table_end = HEADER_BYTES + 4 + TAG_ENTRY_BYTES * count
    entries, seen = [], {}
    for i in range(count):
        raw_sig, offset, size = struct.unpack_from(">4sII", data, HEADER_BYTES + 4 + 12 * i)
        sig = _sig(raw_sig)
        if sig in seen:
            if seen[sig] != (offset, size):
                report.warning("tags.duplicate", "signature appears twice in the tag table",
                               tag=sig)
            continue
        seen[sig] = (offset, size)
        if offset < table_end or offset > end or size > end - offset:
            report.error("tags.bounds", f"{size} bytes at offset {offset} lie outside the tag "
                                        f"data ({table_end}-{end})", tag=sig)
            continue
        if offset % 4:
            report.error("tags.alignment", f"offset {offset} is not a multiple of 4", tag=sig)
        if size < 8:
            report.error("tags.bounds", f"{size} bytes cannot hold a type signature", tag=sig)
            continue
        if any(data[offset + 4:offset + 8]):
            report.warning("tags.reserved", "the 4 reserved bytes after the type signature "
                                            "are not zero", tag=sig)
        entries.append((sig, offset, size))
    _check_overlaps(entries, report)
    return entries


def _check_overlaps(entries, report) -> None:
    """Tags may share data only whole (same offset and size)."""
    spans = sorted({(o, s) for _, o, s in entries})
    names = {}
    for sig, o, s in entries:
        names.setdefault((o, s), []).append(sig)
    for (o1, s1), (o2, s2) in zip(spans, spans[1:]):
        if o2 < o1 + s1:
            a, b = names[(o1, s1)][0], names[(o2, s2)][0]
            report.error("tags.overlap", f"data at {o1}-{o1 + s1} overlaps tag {b.strip()} at "
                                         f"{o2}-{o2 + s2}", tag=a)


def _check_id(data: bytes, size: int, n: int, report) -> None:
    stored = data[84:100]
    if not any(stored):
        report.info("header.id", "no profile ID (the field is zero)")
        return
    if size > n:
        report.error("header.id", "the profile ID cannot be checked on a truncated file")
        return
    if profile_id(data[:size]) != stored:
        report.error("header.id", f"profile ID {stored.hex()} is not the MD5 of the profile "
                                  f"({profile_id(data[:size]).hex()})")
