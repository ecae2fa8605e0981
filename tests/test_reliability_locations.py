"""Every table reader's errors name the file and line, and the column when the error is
about a cell (issue #18): one form everywhere, ``file:line (column NAME): message``
(:func:`appear_cli.errors.located`); a column without a name is its number from 1."""

from __future__ import annotations

import re

import pytest

from appear_cli.errors import AppearError
from appear_cli.io import cgats
from appear_cli.io.colourdata import ColourDataStream, read_colour_data
from appear_cli.io.gonio import read_gonio
from appear_cli.io.spectra import SpectraStream, XyzStream, read_spectra, read_xyz

CG = "CGATS.17\nBEGIN_DATA_FORMAT\n{fields}\nEND_DATA_FORMAT\nBEGIN_DATA\n{rows}END_DATA\n"


def _cgats(fields, rows):
    return CG.format(fields=fields, rows="".join(r + "\n" for r in rows))


CASES = [
    # reader, file name, text, file:line (column X): message
    (read_spectra, "s.txt", _cgats("SAMPLE_ID SPECTRAL_NM400 SPECTRAL_NM500",
                                   ["1 0.1 0.2", "2 0.1 x"]), 7, "SPECTRAL_NM500", "expected a number"),
    (read_spectra, "s.txt", _cgats("SAMPLE_ID SPECTRAL_NM400 SPECTRAL_NM500", ["1 0.1"]),
     6, "SPECTRAL_NM500", "ragged row"),
    (read_spectra, "s.csv", "name,400,500\na,0.1,0.2\nb,0.3\n", 3, "500", "ragged row"),
    (read_spectra, "s.csv", "name,400,500\na,0.1,oops\n", 2, "500", "expected a number"),
    (read_spectra, "s.csv", "nm,a,b\n400,0.1,0.2\n500,0.3,zz\n", 3, "b", "expected a number"),
    (read_xyz, "x.csv", "name,X,Y,Z\na,1,2,3\nb,1,2\n", 3, "Z", "ragged row"),
    (read_xyz, "x.csv", "name,X,Y,Z\na,1,2,3\nb,1,nan,3\n", 3, "Y", "not a finite number"),
    (read_xyz, "x.txt", _cgats("SAMPLE_ID XYZ_X XYZ_Y XYZ_Z", ["1 1 2 3", "2 1 2 q"]),
     7, "XYZ_Z", "expected a number"),
    (cgats.read_cgats, "t.txt", _cgats("A B C", ["1 2 3", "1 2 3 4"]), 7, "4", "ragged row"),
    (read_colour_data, "c.csv", "R,G,B\n1,2,3\n1,x,3\n", 3, "G", "bad number"),
    (read_colour_data, "c.csv", "1,2,3\n1,2\n", 2, "3", "2 values, 3 expected"),
    (read_colour_data, "c.txt", "'RGB '\nicEncodeFloat\n1 2 3\n1 2 y\n", 4, "3", "bad number"),
    (read_colour_data, "c.txt", "'RGB '\nicEncodeFloat\n1 2 3 4\n", 3, "4", "4 values, 3 expected"),
    (read_colour_data, "n.txt", "'nmcl'\nicEncodeValue\n{ \"Red\" } abc\n", 3, "2", "bad tint"),
    (read_gonio, "g.csv", "sample,theta_i,theta_r,X,Y,Z\na,10,20,1,2,3\na,10,20,1,2\n",
     3, "Z", "5 cells"),
    (read_gonio, "g.csv", "sample,theta_i,theta_r,X,Y,Z\na,10,20,1,2,3\na,10,20,1,2,3\n",
     3, "theta_r", "has this geometry already"),
    (read_gonio, "g.csv", "sample,theta_i,theta_r,X,Y,Z\na,10,95,1,2,3\n", 2, "theta_r",
     "beyond 90 degrees"),
    (read_gonio, "g.csv", "sample,theta_i,theta_r,X,Y,Z\na,10,20,1,-2,3\n", 2, "Y", "negative value"),
    (read_gonio, "g.txt", _cgats("SAMPLE_ID theta_i theta_r XYZ_X XYZ_Y XYZ_Z",
                                 ["a 10 20 1 2 3", "b 10 20 1 x 3"]), 7, "XYZ_Y", "not a number"),
]


@pytest.mark.parametrize("reader, name, text, line, column, message", CASES,
                         ids=[f"{c[0].__name__}-{c[1]}-{c[5].split()[0]}-{i}" for i, c in enumerate(CASES)])
def test_cell_errors_name_file_line_and_column(tmp_path, reader, name, text, line, column, message):
    p = tmp_path / name
    p.write_text(text)
    with pytest.raises(AppearError) as info:
        reader(p)
    assert re.match(rf"{re.escape(str(p))}:{line} \(column {re.escape(column)}\): .*{message}",
                    str(info.value)), str(info.value)


@pytest.mark.parametrize("reader, name, text, line, message", [
    (read_xyz, "x.csv", "name,X,Y\na,1,2\n", 1, "missing field XYZ_X"),
    (read_spectra, "s.txt", _cgats("SAMPLE_ID A", ["1 2"]), 3, "no spectral fields"),
    (read_gonio, "g.csv", "# quantity = brdf\nsample,theta_i,X,Y,Z\na,10,1,2,3\n", 2,
     "missing column 'theta_r'"),
    (read_gonio, "g.csv", "sample,theta_i,theta_r,phi_i,X,Y,Z\na,1,2,3,4,5,6\n", 1, "phi_i and phi_r"),
    (read_gonio, "g.csv", "sample,theta_i,theta_r,X,Y\na,1,2,3,4\n", 1, "all three columns"),
])
def test_header_errors_name_the_header_line(tmp_path, reader, name, text, line, message):
    p = tmp_path / name
    p.write_text(text)
    with pytest.raises(AppearError, match=rf"{re.escape(str(p))}:{line}: .*{message}"):
        reader(p)


def test_streamed_readers_say_the_same(tmp_path):
    """The block readers give the whole readers' messages, located the same way."""
    for stream, name, text in [
            (lambda p: list(XyzStream(p).chunks(1)), "x.csv", "name,X,Y,Z\na,1,2,3\nb,1,2,w\n"),
            (lambda p: list(SpectraStream(p).chunks(1)), "s.csv", "name,400,500\na,0.1,0.2\nb,0.3,v\n"),
            (lambda p: list(ColourDataStream(p).chunks(1)), "c.csv", "R,G,B\n1,2,3\n1,2,u\n")]:
        p = tmp_path / name
        p.write_text(text)
        with pytest.raises(AppearError, match=rf"{re.escape(str(p))}:3 \(column \w+\): "):
            stream(p)
