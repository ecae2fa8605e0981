"""Colour data files: the reference's text format (the kit's own data files) and CSV."""

from __future__ import annotations

import numpy as np
import pytest

from appear_cli.errors import AppearError
from appear_cli.io import colourdata as cd
from tests.conftest import shared_path


def test_reads_the_kits_data_files():
    root = shared_path("iccmax-conformance", "profiles")
    d = cd.read_colour_data(root / "SpecRef" / "sixChanTest.txt")
    assert d.space == "6CLR" and d.encoding == "icEncodeFloat"
    assert d.values.shape[1] == 6
    np.testing.assert_array_equal(d.values[:2], [[1.0] * 6, [0.5] * 6])
    d = cd.read_colour_data(root / "CalcTest" / "rgbExercise8bit.txt")
    assert (d.space, d.encoding) == ("RGB ", "icEncode8Bit")  # written 'icEncode8bit' there
    d = cd.read_colour_data(root / "Named" / "NamedColorTest.txt")
    assert d.space == "nmcl" and d.names[:2] == ["Black", "Black"]
    np.testing.assert_array_equal(d.values[:2, 0], [0.0, 1.0])


def test_space_channels():
    assert cd.space_channels("RGB ") == 3
    assert cd.space_channels("nc0024") == 36
    assert cd.space_channels("mc0007") == 7
    assert cd.space_channels("rs001F") == 31
    assert cd.space_channels("ACLR") == 10
    with pytest.raises(ValueError):
        cd.space_channels("abcd")


@pytest.mark.parametrize("suffix", [".txt", ".csv"])
def test_round_trip(tmp_path, suffix):
    rng = np.random.default_rng(5)
    vals = rng.random((7, 4))
    vals[2, 1] = np.nan
    data = cd.ColourData(vals, space="CMYK", encoding="icEncodeFloat",
                         channels=["C", "M", "Y", "K"])
    path = tmp_path / f"out{suffix}"
    cd.write_colour_data(path, data)
    back = cd.read_colour_data(path)
    np.testing.assert_allclose(back.values, vals, atol=5e-10)
    if suffix == ".csv":
        assert back.channels == ["C", "M", "Y", "K"]
    else:
        assert (back.space, back.encoding) == ("CMYK", "icEncodeFloat")
    text = path.read_bytes()
    cd.write_colour_data(path, data)
    assert path.read_bytes() == text


def test_named_round_trip(tmp_path):
    data = cd.ColourData(np.array([[1.0], [0.25]]), "nmcl", "icEncodeValue", names=["Red", "Light Blue"])
    cd.write_colour_data(tmp_path / "n.txt", data)
    back = cd.read_colour_data(tmp_path / "n.txt")
    assert back.names == ["Red", "Light Blue"]
    np.testing.assert_array_equal(back.values, data.values)


@pytest.mark.parametrize("text,match", [
    ("RGB\nicEncodeFloat\n1 2 3\n", r":1: first line"),
    ("'QQQQ'\nicEncodeFloat\n", r":1: unknown colour space"),
    ("'RGB '\nicEncodeNothing\n", r":2: unknown encoding"),
    ("'RGB '\nicEncodeFloat\n\n1 2 3\n1 2\n", r":5 \(column 3\): 2 values, 3 expected"),
    ("'RGB '\nicEncodeFloat\n1 2 x\n", r":3 \(column 3\): bad number"),
    ("'nmcl'\nicEncodeValue\nRed 1\n", r":3: expected"),
])
def test_bad_reference_text(tmp_path, text, match):
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(AppearError, match=match):
        cd.read_colour_data(path)


def test_bad_csv(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("R,G,B\n1,2,3\n1,2\n")
    with pytest.raises(AppearError, match=r"bad.csv:3 \(column B\): 2 values, 3 expected"):
        cd.read_colour_data(path)
    path.write_text("R,G,B\n1,oops,3\n")
    with pytest.raises(AppearError, match=r"bad.csv:2 \(column G\): bad number"):
        cd.read_colour_data(path)


#: The American spellings of earlier versions and what they are called now (issue #17 item 7),
#: written out here rather than read from the compatibility module.
_EARLIER = [("ColorData", "ColourData"), ("ColorDataStream", "ColourDataStream"),
            ("ColorDataWriter", "ColourDataWriter"), ("read_color_data", "read_colour_data"),
            ("write_color_data", "write_colour_data"), ("color_data_writer", "colour_data_writer"),
            ("check_color_data_output", "check_colour_data_output"),
            ("NOT_COLOR_DATA_SUFFIXES", "NOT_COLOUR_DATA_SUFFIXES")]


@pytest.mark.parametrize("old, new", _EARLIER)
def test_earlier_spellings_are_the_same_objects(old, new):
    from appear_cli.io import colordata

    assert getattr(colordata, old) is getattr(cd, new)
    assert getattr(colordata, new) is getattr(cd, new)
    assert colordata.EARLIER_SPELLINGS[old] == new


def test_earlier_module_follows_the_new_one():
    """Every public name of ``io.colourdata`` is reachable through ``io.colordata`` (the same
    object), under its British name and, when it has one, its American one."""
    import inspect

    from appear_cli.io import colordata

    public = [n for n, v in vars(cd).items() if not n.startswith("_")
              and not inspect.ismodule(v) and getattr(v, "__module__", cd.__name__) == cd.__name__
              and n not in ("annotations",)]
    assert "read_colour_data" in public and "space_channels" in public
    for name in public:
        assert getattr(colordata, name) is getattr(cd, name), name
        american = name.replace("colour", "color").replace("Colour", "Color").replace("COLOUR", "COLOR")
        assert getattr(colordata, american) is getattr(cd, name), american
    assert set(colordata.__all__) <= set(vars(colordata))


def test_run_color_data_is_run_colour_data():
    from appear_cli.iccmax.cmm import data_stream

    assert data_stream.run_color_data is data_stream.run_colour_data
