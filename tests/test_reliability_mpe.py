"""Element number lists and data files: checked against what the element declares while
they are read (never read whole first); bad external files are clear errors."""

from __future__ import annotations

import os

import numpy as np
import pytest

from appear_cli.errors import AppearError
from appear_cli.iccmax.mpe import parse_element
from appear_cli.iccmax.xmlsafe import parse_xml_string

F = np.float32


def elem(xml: str, base="."):
    return parse_element(parse_xml_string(xml, "e.xml"), base)


def clut_file_xml(name: str, fmt: str = "binary", enc: str = "float", grid=(2, 2, 2), n_out=1):
    return (f'<CLutElement InputChannels="{len(grid)}" OutputChannels="{n_out}">'
            f'<GridPoints>{" ".join(map(str, grid))}</GridPoints>'
            f'<TableData Filename="{name}" Format="{fmt}" FileEncoding="{enc}"/></CLutElement>')


def test_matrix_with_millions_of_numbers_refused_before_parsing():
    numbers = "1 " * 5_000_000
    xml = f'<MatrixElement InputChannels="3" OutputChannels="3"><MatrixData>{numbers}</MatrixData></MatrixElement>'
    # refused at the 10th number (the message says so), not after parsing 5 M numbers; no timing:
    # speed goals live in benchmarks
    with pytest.raises(AppearError, match="more numbers than a 3 x 3 MatrixData declares: at most 9"):
        elem(xml)


def test_matrix_with_its_declared_numbers_is_read():
    M = np.arange(1, 10, dtype=F).reshape(3, 3) / 7
    xml = ('<MatrixElement InputChannels="3" OutputChannels="3"><MatrixData>'
           + " ".join(repr(float(v)) for v in M.ravel()) + "</MatrixData></MatrixElement>")
    assert np.array_equal(elem(xml).apply(np.eye(3, dtype=F)), M.T)


@pytest.mark.parametrize("xml, needle", [
    ('<CLutElement InputChannels="2" OutputChannels="1"><GridPoints>2 2 2 2 2</GridPoints>'
     '<TableData>0 0 0 0</TableData></CLutElement>', "than GridPoints of 2 inputs declares: at most 2"),
    ('<CLutElement InputChannels="1" OutputChannels="1"><GridPoints>2</GridPoints>'
     f'<TableData>{"0 " * 1000}</TableData></CLutElement>', "than the 2 x 1 CLUT declares: at most 2"),
    ('<MatrixElement InputChannels="2" OutputChannels="2"><ConstantData>1 2 3 4 5 6</ConstantData>'
     '</MatrixElement>', "ConstantData of 2 outputs declares: at most 2"),
    ('<CurveSetElement InputChannels="1" OutputChannels="1"><SegmentedCurve><FormulaSegment '
     f'Start="-infinity" End="+infinity" FunctionType="0">{"1 " * 100}</FormulaSegment>'
     '</SegmentedCurve></CurveSetElement>', "a FormulaSegment declares: at most 16"),
])
def test_number_lists_longer_than_declared_refused(xml, needle):
    with pytest.raises(AppearError, match=needle):
        elem(xml)


def test_huge_binary_data_file_for_a_small_clut_refused_from_its_size(tmp_path):
    big = tmp_path / "big.bin"
    with open(big, "wb") as fh:                 # 100 MB, sparse: nothing is written or read
        fh.truncate(100 * 1024 * 1024)
    with pytest.raises(AppearError, match=r"26,214,400 float32 values, more than the 8 x 1 CLUT declares: at most 8"):
        elem(clut_file_xml("big.bin"), tmp_path)


def test_long_text_data_file_refused_at_the_first_megabyte(tmp_path):
    (tmp_path / "big.txt").write_text("0.5\n" * 2_000_000)          # 8 MB
    with pytest.raises(AppearError, match="more numbers than the 8 x 1 CLUT declares: at most 8"):
        elem(clut_file_xml("big.txt", fmt="text"), tmp_path)


@pytest.mark.parametrize("fmt", ["binary", "text"])
def test_clut_data_file_of_the_right_size_is_read(tmp_path, fmt):
    values = (np.arange(8, dtype=F) / 7).astype(">f4")
    if fmt == "binary":
        (tmp_path / "t.dat").write_bytes(values.tobytes())
    else:       # a chunk boundary inside numbers is harmless: written with long padding
        (tmp_path / "t.dat").write_text(" " * 1048570 + " ".join(repr(float(v)) for v in values))
    e = elem(clut_file_xml("t.dat", fmt=fmt), tmp_path)
    corners = np.array([[i >> 2 & 1, i >> 1 & 1, i & 1] for i in range(8)], F)
    assert np.array_equal(e.apply(corners)[:, 0], values.astype(F))


def test_binary_file_not_a_whole_number_of_elements(tmp_path):
    (tmp_path / "odd.bin").write_bytes(b"\x00" * 7)
    with pytest.raises(AppearError, match=r"data file of 7 bytes: not a whole number of 2-byte values"):
        elem(clut_file_xml("odd.bin", enc="int16"), tmp_path)


def test_bad_external_files_are_named(tmp_path):
    (tmp_path / "a").symlink_to(tmp_path / "b")
    (tmp_path / "b").symlink_to(tmp_path / "a")
    os.mkfifo(tmp_path / "fifo")
    (tmp_path / "folder").mkdir()
    for name, needle in [("a", "symlink loop"), ("x" * 5000, "too long"),
                         ("fifo", "not a regular file"), ("folder", "is a directory"),
                         ("d/" * 3000 + "x", "too long")]:
        with pytest.raises(AppearError, match=needle) as info:
            elem(clut_file_xml(name), tmp_path)
        assert str(info.value).startswith("e.xml:1: ") and len(str(info.value)) < 700


def test_unicode_separators_are_counted_too():
    numbers = "1\u2003" * 100                 # EM SPACE: str.split() splits on it
    xml = f'<MatrixElement InputChannels="3" OutputChannels="3"><MatrixData>{numbers}</MatrixData></MatrixElement>'
    with pytest.raises(AppearError, match="declares: at most 9"):
        elem(xml)


def test_xml_larger_than_the_cap_refused_from_its_size(tmp_path):
    from appear_cli.iccmax.profile import load_profile
    from appear_cli.iccmax.xmlsafe import MAX_XML_BYTES

    p = tmp_path / "huge.xml"
    with open(p, "wb") as fh:                  # sparse: never read
        fh.write(b"<IccProfile>")
        fh.truncate(MAX_XML_BYTES + 1)
    with pytest.raises(AppearError, match="huge.xml: XML larger than 67108864 bytes"):
        load_profile(p)
