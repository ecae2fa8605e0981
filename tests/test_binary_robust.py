"""Damaged and hostile binary profiles: a clear AppearError (exit 2 from the CLI), never a
traceback, a hang or an allocation beyond the caps (issue #11)."""

from __future__ import annotations

import random
import struct
import tracemalloc

import pytest
from click.testing import CliRunner

from appear_cli.cli import main
from appear_cli.errors import AppearError
from appear_cli.iccmax import binary
from appear_cli.iccmax.binary.caps import MAX_DEPTH
from appear_cli.iccmax.binary.header import profile_id
from appear_cli.iccmax.xmlsafe import parse_xml_string
from tests.conftest import ROOT

SMALL = ROOT / "fixtures" / "golden" / "mid-ward.icc"


def _fix_size(data: bytearray) -> bytes:
    struct.pack_into(">I", data, 0, len(data))
    return bytes(data)


def test_truncated_at_every_length():
    data = SMALL.read_bytes()
    for n in range(len(data)):
        cut = data[:n]
        with pytest.raises(AppearError):
            binary.decode(cut, "cut.icc")
        # with the size field made to agree, the damage is found further in
        if n >= 132:
            with pytest.raises(AppearError):
                binary.decode(_fix_size(bytearray(cut)), "cut.icc")


def test_size_field_disagreeing_with_the_file():
    data = bytearray(SMALL.read_bytes())
    struct.pack_into(">I", data, 0, len(data) + 4)
    with pytest.raises(AppearError, match="size field says"):
        binary.decode(bytes(data), "x.icc")
    with pytest.raises(AppearError, match="size field says"):
        binary.decode(bytes(data) + b"\0" * 8, "x.icc")


def _table(data: bytes) -> list[int]:
    count = struct.unpack_from(">I", data, 128)[0]
    return [132 + 12 * i for i in range(count)]


@pytest.mark.parametrize("field, value", [(4, 1 << 31), (4, 0xFFFFFFF0), (8, 0xFFFFFFFF),
                                          (8, 0), (4, 0)])
def test_tag_offsets_and_sizes_beyond_the_file(field, value):
    data = bytearray(SMALL.read_bytes())
    for entry in _table(data):
        bad = bytearray(data)
        struct.pack_into(">I", bad, entry + field, value)
        with pytest.raises(AppearError, match="lies outside|truncated|at least"):
            binary.decode(bytes(bad), "x.icc")


def test_huge_counts_are_refused_before_allocating():
    data = bytearray(SMALL.read_bytes())
    tracemalloc.start()
    try:
        struct.pack_into(">I", data, 128, 0xFFFFFFFF)            # tag count
        with pytest.raises(AppearError, match="cap|truncated"):
            binary.decode(bytes(data), "x.icc")
        data = bytearray(SMALL.read_bytes())
        # every uInt32 inside the tags set to a huge count, one at a time
        start = 132 + 12 * struct.unpack_from(">I", data, 128)[0]
        for pos in range(start, len(data) - 4, 4):
            bad = bytearray(data)
            struct.pack_into(">I", bad, pos, 0x7FFFFFFF)
            try:
                binary.decode(bytes(bad), "x.icc")
            except AppearError:
                pass
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 64 * 1024 * 1024


def _nested_calculators(depth: int) -> str:
    inner = ('<CalculatorElement InputChannels="1" OutputChannels="1"><MainFunction>'
             '{ in(0,1) out(0,1) }</MainFunction></CalculatorElement>')
    for _ in range(depth):
        inner = ('<CalculatorElement InputChannels="1" OutputChannels="1"><SubElements>'
                 f'{inner}</SubElements><MainFunction>{{ in(0,1) calc(0) out(0,1) }}'
                 '</MainFunction></CalculatorElement>')
    return inner


def _profile_xml(element: str) -> str:
    golden = (ROOT / "fixtures" / "golden" / "mid-ward.xml").read_text(encoding="utf-8")
    head = golden.split("<Tags>")[0]
    return (f'{head}<Tags><multiProcessElementType><TagSignature>A2M0</TagSignature>'
            f'<MultiProcessElements InputChannels="1" OutputChannels="1">{element}'
            '</MultiProcessElements></multiProcessElementType></Tags></IccProfile>')


def test_sub_element_recursion_is_capped():
    ok = binary.encode(parse_xml_string(_profile_xml(_nested_calculators(MAX_DEPTH - 3))))
    assert binary.decode(ok, "ok.icc") is not None
    with pytest.raises(AppearError, match="nested deeper"):
        binary.encode(parse_xml_string(_profile_xml(_nested_calculators(MAX_DEPTH + 2))))
    # a binary nesting too deep (written by hand: each calc's only sub-element is the next)
    deep = bytearray(ok)
    blob = _deep_calc(MAX_DEPTH + 5)
    mpet = deep.find(b"mpet")
    tag = (b"mpet" + bytes(4) + struct.pack(">HHI", 1, 1, 1) + struct.pack(">II", 24, len(blob))
           + blob)
    deep[mpet:] = tag
    struct.pack_into(">I", deep, 132 + 8, len(tag))
    with pytest.raises(AppearError, match="nested deeper"):
        binary.decode(_fix_size(deep), "deep.icc")


def _deep_calc(depth: int) -> bytes:
    func = b"func" + bytes(4) + struct.pack(">I", 1) + b"in  " + bytes(4)
    body = b"calc" + bytes(4) + struct.pack(">HHI", 1, 1, 0) + struct.pack(">II", 20, len(func))
    body += func
    for _ in range(depth):
        head = b"calc" + bytes(4) + struct.pack(">HHI", 1, 1, 1)
        table_len = 16
        func_off = len(head) + table_len
        sub_off = func_off + len(func)
        body = (head + struct.pack(">IIII", func_off, len(func), sub_off, len(body)) + func
                + body)
    return body


def test_unknown_tag_type_is_kept_and_unknown_element_named():
    data = bytearray(SMALL.read_bytes())
    off = struct.unpack_from(">I", data, 132 + 12 * 2 + 4)[0]      # mcta, a tagArrayType
    data[off:off + 4] = b"zzzz"
    tree = binary.decode(bytes(data), "x.icc")
    raw = tree.find("Tags/PrivateType")
    assert raw is not None and raw.get("type") == "zzzz"
    again = bytearray(binary.encode(tree))
    again[84:100] = bytes(16)
    ref = bytearray(data)
    ref[84:100] = bytes(16)
    assert again == ref                          # kept byte for byte (ID recomputed)
    data = bytearray(SMALL.read_bytes())
    calc = data.find(b"calc")
    data[calc:calc + 4] = b"qqqq"
    with pytest.raises(AppearError, match="unknown processing element 'qqqq'.*|.*A2M0"):
        binary.decode(bytes(data), "x.icc")


def test_random_damage_never_escapes(tmp_path):
    """A seeded mutation run over the small golden binaries through decode and encode."""
    rng = random.Random(1234)
    files = sorted((ROOT / "fixtures" / "golden").glob("m*.icc"))
    for i in range(300):
        data = bytearray(rng.choice(files).read_bytes())
        for _ in range(rng.randint(1, 6)):
            k = rng.randrange(128, len(data) - 4)
            if rng.random() < 0.5:
                data[k] = rng.randrange(256)
            else:
                struct.pack_into(">I", data, k & ~3, rng.choice([0, 0xFFFFFFFF, 0x7FFFFFFF,
                                                                len(data), 1 << 16]))
        try:
            binary.encode(binary.decode(bytes(data), "m.icc"))
        except AppearError:
            pass


def test_cli_exit_2_no_traceback(tmp_path):
    bad = tmp_path / "bad.icc"
    bad.write_bytes(SMALL.read_bytes()[:700])
    for args in (["convert", str(bad), str(tmp_path / "o.xml")],
                 ["apply", str(bad), str(tmp_path / "in.txt"), str(tmp_path / "o.txt")]):
        (tmp_path / "in.txt").write_text("'RGB '\n0 0 0\n")
        res = CliRunner().invoke(main, args)
        assert res.exit_code == 2, res.output
        assert res.output.startswith("Error: ") and "Traceback" not in res.output
        assert not (tmp_path / "o.xml").exists() and not (tmp_path / "o.txt").exists()


def test_profile_id_is_md5_of_ICC1_7_2_18():
    import hashlib

    data = bytearray(SMALL.read_bytes())
    expect = bytearray(data)
    expect[44:48] = expect[64:68] = bytes(4)
    expect[84:100] = bytes(16)
    assert profile_id(bytes(data)) == hashlib.md5(bytes(expect)).digest() == data[84:100]
