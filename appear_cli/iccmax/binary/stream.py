"""Bounded big-endian byte reader and writer for binary ICC profiles.

:class:`ByteReader` reads from a window ``[start, end)`` of the profile's bytes; every read
checks the bytes that remain and raises :class:`AppearError` naming the file, the offset and
what was being read, so truncated or lying files never raise ``struct.error`` or
``IndexError`` and never allocate more than they hold. Offsets inside a tag (MPE element
positions, lutAtoB offsets, string offsets) are relative to the window's ``start``.

:class:`ByteWriter` appends to a ``bytearray``; :meth:`ByteWriter.align4` pads with zeros to
a 4-byte boundary as the reference's ``CIccIO::Align32`` does.
"""

from __future__ import annotations

import struct

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.binary.caps import MAX_VALUES
from appear_cli.iccmax.binary.numbers import (f16_to_float, float_to_f16, from_s15f16,
                                               from_u16f16, from_u8f8, to_s15f16, to_u16f16,
                                               to_u8f8)

_U16, _U32, _I32, _U64 = struct.Struct(">H"), struct.Struct(">I"), struct.Struct(">i"), \
    struct.Struct(">Q")
_F32, _F64 = struct.Struct(">f"), struct.Struct(">d")

#: numpy dtypes of the array readers: code -> big-endian dtype.
_DTYPES = {"u8": ">u1", "u16": ">u2", "u32": ">u4", "u64": ">u8", "i32": ">i4",
           "f16": ">u2", "f32": ">f4", "f64": ">f8"}


class ByteReader:
    """Read big-endian values from ``data[start:end]``; ``pos`` is absolute in ``data``.

    Parameters
    ----------
    data : bytes-like
        The profile's bytes (``bytes``, ``bytearray``, ``memoryview`` or a memory map).
    where : str
        The file named in every error (:class:`~appear_cli.errors.AppearError`).
    start : int, optional
        The window's first byte.
    end : int or None, optional
        One past the window's last byte; None: the end of ``data``.
    """

    __slots__ = ("data", "start", "end", "pos", "where")

    def __init__(self, data, where: str, start: int = 0, end: int | None = None):
        self.data = data
        self.where = where
        self.start = start
        self.end = len(data) if end is None else end
        self.pos = start

    # -- bounds ------------------------------------------------------------------------

    @property
    def remaining(self) -> int:
        """Bytes left in the window after the current position."""
        return self.end - self.pos

    @property
    def offset(self) -> int:
        """Position relative to the window's start."""
        return self.pos - self.start

    def fail(self, message: str):
        """Raise the error of a bad file, located at the reader's file.

        Parameters
        ----------
        message : str
            What is wrong.

        Raises
        ------
        AppearError
            Always.
        """
        raise AppearError(message, where=self.where)

    def need(self, n: int, what: str) -> None:
        """Check that ``n`` bytes remain in the window.

        Parameters
        ----------
        n : int
            The bytes needed.
        what : str
            What is being read, named in the error.

        Raises
        ------
        AppearError
            ``n`` is negative or more than remain (a truncated file).
        """
        if n < 0 or n > self.end - self.pos:
            self.fail(f"truncated: {what} needs {n} bytes at offset {self.pos}, "
                      f"{max(self.end - self.pos, 0)} left")

    def seek(self, offset: int, what: str) -> None:
        """Move to ``offset`` from the window's start (must lie inside the window).

        Parameters
        ----------
        offset : int
            Bytes from the window's start.
        what : str
            What the offset points to, named in the error.

        Raises
        ------
        AppearError
            The offset lies outside the window.
        """
        if not 0 <= offset <= self.end - self.start:
            self.fail(f"{what}: offset {offset} lies outside its {self.end - self.start} bytes")
        self.pos = self.start + offset

    def sub(self, offset: int, size: int, what: str) -> "ByteReader":
        """A reader over ``size`` bytes at ``offset`` from this window's start.

        Parameters
        ----------
        offset : int
            Bytes from this window's start.
        size : int
            The new window's length in bytes.
        what : str
            What the window holds, named in the error.

        Returns
        -------
        ByteReader
            A reader of the same data and file, positioned at the new window's start.

        Raises
        ------
        AppearError
            The new window does not lie inside this one.
        """
        length = self.end - self.start
        if offset < 0 or size < 0 or offset > length or size > length - offset:
            self.fail(f"{what}: {size} bytes at offset {offset} lie outside the {length} bytes "
                      "that hold it")
        return ByteReader(self.data, self.where, self.start + offset, self.start + offset + size)

    def check_count(self, count: int, item_bytes: int, what: str, cap: int = MAX_VALUES) -> int:
        """``count`` items of ``item_bytes`` each must fit the remaining bytes and the cap.

        Checked before allocating, so that a lying count never allocates more than the
        file holds.

        Parameters
        ----------
        count : int
            The number of items a field announces.
        item_bytes : int
            Bytes per item.
        what : str
            What the items are, named in the error.
        cap : int, optional
            The most items allowed (:data:`~appear_cli.iccmax.binary.caps.MAX_VALUES`).

        Returns
        -------
        int
            ``count``.

        Raises
        ------
        AppearError
            More than ``cap`` items, or fewer bytes left than they need.
        """
        if count > cap:
            self.fail(f"{what}: {count} items exceed the cap of {cap}")
        if count * item_bytes > self.end - self.pos:
            self.fail(f"truncated: {what} needs {count} x {item_bytes} bytes at offset "
                      f"{self.pos}, {max(self.end - self.pos, 0)} left")
        return count

    # -- scalars -----------------------------------------------------------------------

    def raw(self, n: int, what: str = "data") -> bytes:
        """The next ``n`` bytes.

        Parameters
        ----------
        n : int
            How many bytes.
        what : str, optional
            What is being read, named in the error of a truncated file (as for every
            reader below).

        Returns
        -------
        bytes
            A copy of the bytes; the position moves past them.

        Raises
        ------
        AppearError
            Fewer than ``n`` bytes remain.
        """
        self.need(n, what)
        out = bytes(self.data[self.pos:self.pos + n])
        self.pos += n
        return out

    def skip(self, n: int, what: str = "padding") -> None:
        """Move past ``n`` bytes.

        Parameters
        ----------
        n, what
            As :meth:`raw`.
        """
        self.need(n, what)
        self.pos += n

    def u8(self, what: str = "uInt8") -> int:
        """Read a uInt8.

        Parameters
        ----------
        what : str, optional
            As :meth:`raw`.
        """
        self.need(1, what)
        v = self.data[self.pos]
        self.pos += 1
        return v

    def _unpack(self, s: struct.Struct, what: str):
        self.need(s.size, what)
        v = s.unpack_from(self.data, self.pos)[0]
        self.pos += s.size
        return v

    def u16(self, what: str = "uInt16") -> int:
        """Read a big-endian uInt16.

        Parameters
        ----------
        what : str, optional
            As :meth:`raw`.
        """
        return self._unpack(_U16, what)

    def u32(self, what: str = "uInt32") -> int:
        """Read a big-endian uInt32.

        Parameters
        ----------
        what : str, optional
            As :meth:`raw`.
        """
        return self._unpack(_U32, what)

    def i32(self, what: str = "sInt32") -> int:
        """Read a big-endian sInt32.

        Parameters
        ----------
        what : str, optional
            As :meth:`raw`.
        """
        return self._unpack(_I32, what)

    def u64(self, what: str = "uInt64") -> int:
        """Read a big-endian uInt64.

        Parameters
        ----------
        what : str, optional
            As :meth:`raw`.
        """
        return self._unpack(_U64, what)

    def f32(self, what: str = "float32") -> float:
        """Read a big-endian IEEE float32.

        Parameters
        ----------
        what : str, optional
            As :meth:`raw`.
        """
        return self._unpack(_F32, what)

    def f64(self, what: str = "float64") -> float:
        """Read a big-endian IEEE float64.

        Parameters
        ----------
        what : str, optional
            As :meth:`raw`.
        """
        return self._unpack(_F64, what)

    def f16(self, what: str = "float16") -> float:
        """Read a big-endian IEEE half float (float16) as a Python float.

        Parameters
        ----------
        what : str, optional
            As :meth:`raw`.
        """
        return float(f16_to_float(np.array([self.u16(what)], dtype=np.uint16))[0])

    def s15f16(self, what: str = "s15Fixed16") -> float:
        """Read an s15Fixed16Number as a float.

        Parameters
        ----------
        what : str, optional
            As :meth:`raw`.
        """
        return from_s15f16(self.i32(what))

    def u16f16(self, what: str = "u16Fixed16") -> float:
        """Read a u16Fixed16Number as a float.

        Parameters
        ----------
        what : str, optional
            As :meth:`raw`.
        """
        return from_u16f16(self.u32(what))

    def u8f8(self, what: str = "u8Fixed8") -> float:
        """Read a u8Fixed8Number as a float.

        Parameters
        ----------
        what : str, optional
            As :meth:`raw`.
        """
        return from_u8f8(self.u16(what))

    def sig(self, what: str = "signature") -> int:
        """Read a 4-byte signature as its uInt32 value.

        Parameters
        ----------
        what : str, optional
            As :meth:`raw`.
        """
        return self.u32(what)

    # -- arrays ------------------------------------------------------------------------

    def array(self, code: str, count: int, what: str, cap: int = MAX_VALUES) -> np.ndarray:
        """``count`` big-endian values of type ``code`` as a native numpy array.

        Parameters
        ----------
        code : str
            One of ``u8 u16 u32 u64 i32 f16 f32 f64``; f16 gives the raw uint16 bit
            patterns (see :mod:`.numbers`).
        count : int
            How many values.
        what : str
            What is being read, named in the error.
        cap : int, optional
            As :meth:`check_count`.

        Returns
        -------
        ndarray, shape (count,)
            The values in native byte order; the position moves past them.

        Raises
        ------
        AppearError
            More than ``cap`` values, or fewer bytes left than they need.
        """
        dt = np.dtype(_DTYPES[code])
        self.check_count(count, dt.itemsize, what, cap)
        out = np.frombuffer(self.data, dtype=dt, count=count, offset=self.pos)
        self.pos += count * dt.itemsize
        return out.astype(dt.newbyteorder("="))


class ByteWriter:
    """Append big-endian values to a growing buffer."""

    __slots__ = ("buf",)

    def __init__(self):
        self.buf = bytearray()

    def tell(self) -> int:
        """The number of bytes written so far."""
        return len(self.buf)

    def getvalue(self) -> bytes:
        """A copy of the bytes written."""
        return bytes(self.buf)

    def raw(self, data: bytes) -> None:
        """Append bytes as they are.

        Parameters
        ----------
        data : bytes-like
            The bytes.
        """
        self.buf += data

    def zeros(self, n: int) -> None:
        """Append ``n`` zero bytes.

        Parameters
        ----------
        n : int
            How many.
        """
        self.buf += bytes(n)

    def align4(self) -> None:
        """Pad with zeros to a multiple of 4 bytes (the reference's ``Align32``)."""
        self.buf += bytes(-len(self.buf) % 4)

    def u8(self, v: int) -> None:
        """Append a uInt8 (the low 8 bits of ``v``).

        Parameters
        ----------
        v : int
            The value (a float for the floating and fixed-point writers below).
        """
        self.buf.append(v & 0xFF)

    def u16(self, v: int) -> None:
        """Append a big-endian uInt16 (the low 16 bits).

        Parameters
        ----------
        v : int
            As :meth:`u8`.
        """
        self.buf += _U16.pack(v & 0xFFFF)

    def u32(self, v: int) -> None:
        """Append a big-endian uInt32 (the low 32 bits).

        Parameters
        ----------
        v : int
            As :meth:`u8`.
        """
        self.buf += _U32.pack(v & 0xFFFFFFFF)

    def i32(self, v: int) -> None:
        """Append a big-endian sInt32.

        Parameters
        ----------
        v : int
            As :meth:`u8`.
        """
        self.buf += _I32.pack(v)

    def u64(self, v: int) -> None:
        """Append a big-endian uInt64 (the low 64 bits).

        Parameters
        ----------
        v : int
            As :meth:`u8`.
        """
        self.buf += _U64.pack(v & 0xFFFFFFFFFFFFFFFF)

    def f32(self, v: float) -> None:
        """Append a big-endian IEEE float32.

        Parameters
        ----------
        v : float
            As :meth:`u8`.
        """
        self.buf += _F32.pack(v)

    def f64(self, v: float) -> None:
        """Append a big-endian IEEE float64.

        Parameters
        ----------
        v : float
            As :meth:`u8`.
        """
        self.buf += _F64.pack(v)

    def f16(self, v: float) -> None:
        """Append a big-endian IEEE half float (float16).

        Parameters
        ----------
        v : float
            As :meth:`u8`.
        """
        self.u16(int(float_to_f16(np.array([v], dtype=np.float32))[0]))

    def s15f16(self, v: float) -> None:
        """Append an s15Fixed16Number.

        Parameters
        ----------
        v : float
            As :meth:`u8`.
        """
        self.u32(to_s15f16(v))

    def u16f16(self, v: float) -> None:
        """Append a u16Fixed16Number.

        Parameters
        ----------
        v : float
            As :meth:`u8`.
        """
        self.u32(to_u16f16(v))

    def u8f8(self, v: float) -> None:
        """Append a u8Fixed8Number.

        Parameters
        ----------
        v : float
            As :meth:`u8`.
        """
        self.u16(to_u8f8(v))

    def sig(self, v: int) -> None:
        """Append a 4-byte signature given as its uInt32 value.

        Parameters
        ----------
        v : int
            As :meth:`u8`.
        """
        self.u32(v)

    def put_u32(self, pos: int, v: int) -> None:
        """Overwrite the uInt32 at ``pos`` (offsets and sizes patched after the fact).

        Parameters
        ----------
        pos : int
            Its byte position in the buffer.
        v : int
            The value (the low 32 bits).
        """
        _U32.pack_into(self.buf, pos, v & 0xFFFFFFFF)

    def array(self, code: str, values) -> None:
        """Append values as big-endian ``code``.

        Parameters
        ----------
        code : str
            As :meth:`ByteReader.array`; for f16 the values are converted with
            :func:`float_to_f16`.
        values : array_like
            The values, in order.
        """
        if code == "f16":
            values = float_to_f16(np.asarray(values, dtype=np.float32))
            code = "u16"
        self.buf += np.asarray(values).astype(_DTYPES[code]).tobytes()
