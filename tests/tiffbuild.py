"""A minimal little-endian baseline TIFF writer for tests: any header values (zero sizes,
12-bit or 7-bit samples, tile rows implying gigabytes) that tifffile would not write."""

from __future__ import annotations

import struct


def build_tiff(width: int, height: int, bps: int = 8, spp: int = 1, tile=None,
               rows_per_strip: int | None = None, payload: bytes | None = None,
               sampleformat: int = 1) -> bytes:
    """The bytes of a one-page uncompressed TIFF; segments are zeros unless ``payload``."""
    if tile:
        tw, tl = tile
        nseg = max((-(-width // tw) if tw else 0) * (-(-height // tl) if tl else 0), 1)
        seg_bytes = tw * tl * spp * bps // 8
    else:
        rps = rows_per_strip or max(height, 1)
        nseg = max(-(-height // rps), 1)
        seg_bytes = (width * spp * bps + 7) // 8 * rps
    data = payload if payload is not None else bytes(seg_bytes * nseg)
    offsets = [8 + min(i * seg_bytes, len(data)) for i in range(nseg)]
    entries = [(256, 4, [width]), (257, 4, [height]), (258, 3, [bps] * spp), (259, 3, [1]),
               (262, 3, [1 if spp < 3 else 2]), (277, 3, [spp]), (284, 3, [1]),
               (339, 3, [sampleformat] * spp)]
    if tile:
        entries += [(322, 4, [tile[0]]), (323, 4, [tile[1]]), (324, 4, offsets),
                    (325, 4, [seg_bytes] * nseg)]
    else:
        entries += [(273, 4, offsets), (278, 4, [rps]), (279, 4, [seg_bytes] * nseg)]
    entries.sort()
    ifd = 8 + len(data) + (len(data) % 2)
    extra_at = ifd + 2 + 12 * len(entries) + 4
    body, extra = b"", b""
    for code, typ, values in entries:
        fmt = "H" if typ == 3 else "I"
        packed = struct.pack("<" + fmt * len(values), *values)
        if len(packed) <= 4:
            value = packed.ljust(4, b"\0")
        else:
            value = struct.pack("<I", extra_at + len(extra))
            extra += packed
        body += struct.pack("<HHI", code, typ, len(values)) + value
    head = b"II*\0" + struct.pack("<I", ifd) + data
    return head.ljust(ifd, b"\0") + struct.pack("<H", len(entries)) + body + b"\0" * 4 + extra
