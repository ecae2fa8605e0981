"""CGATS and spectral CSV readers: dialects, real files, alignment, and errors with line numbers."""

from __future__ import annotations

import numpy as np
import pytest

from appear_cli.colorimetry import Grid
from appear_cli.errors import AppearError
from appear_cli.io.cgats import cgats_text, read_cgats, spectral_wavelength, tokenise
from appear_cli.io.spectra import align_spectra, read_spectra, read_xyz
from tests.conftest import shared_path

GRID = Grid(380, 730, 10)


def _cgats(tmp_path, fields, rows, name="t.txt", sep="\t", extra_header="", sets=None, nfields=None):
    lines = ["CGATS.17", 'ORIGINATOR\t"a b\tc"', extra_header,
             f"NUMBER_OF_FIELDS {nfields if nfields is not None else len(fields)}",
             "BEGIN_DATA_FORMAT", sep.join(fields), "END_DATA_FORMAT",
             f"NUMBER_OF_SETS {sets if sets is not None else len(rows)}", "BEGIN_DATA"]
    lines += [sep.join(r) for r in rows]
    lines.append("END_DATA")
    p = tmp_path / name
    p.write_text("\n".join(lines) + "\n")
    return p


def _flat_rows(n, wl, value="0.5", ids=True):
    return [([str(i + 1), f'"S {i}"'] if ids else []) + [value] * len(wl) for i in range(n)]


def test_dialects_are_recognised():
    assert spectral_wavelength("SPECTRAL_NM_380") == 380
    assert spectral_wavelength("SPECTRAL_NM380") == 380
    assert spectral_wavelength("nm380") == 380
    assert spectral_wavelength("NM_395") == 395
    assert spectral_wavelength("CMYK_C") is None
    assert spectral_wavelength("SAMPLE_ID") is None


def test_tokenise_quotes_and_comments():
    assert tokenise('A\t"b c\td"  e # comment', "x") == ["A", "b c\td", "e"]
    assert tokenise('"say ""hi"""', "x") == ['say "hi"']
    with pytest.raises(AppearError, match="x"):
        tokenise('"open', "x")


@pytest.mark.parametrize("dialect", ["SPECTRAL_NM_{}", "SPECTRAL_NM{}", "nm{}"])
@pytest.mark.parametrize("sep", ["\t", " ", "  \t "])
def test_read_dialects_and_separators(tmp_path, dialect, sep):
    wl = list(range(380, 740, 10))
    fields = ["SAMPLE_ID", "SAMPLE_NAME"] + [dialect.format(w) for w in wl]
    p = _cgats(tmp_path, fields, _flat_rows(3, wl), sep=sep)
    s = read_spectra(p, GRID)
    assert s.reflectance.shape == (3, 36)
    assert np.allclose(s.reflectance, 0.5)
    assert s.names == ["S 0", "S 1", "S 2"]
    assert s.columns["SAMPLE_ID"] == ["1", "2", "3"]


def test_without_ids_and_other_columns_kept(tmp_path):
    wl = list(range(380, 740, 10))
    fields = ["CMYK_C", "CMYK_M"] + [f"SPECTRAL_NM_{w}" for w in wl]
    rows = [["10", "20"] + ["50"] * 36, ["0", "100"] + ["25"] * 36]
    s = read_spectra(_cgats(tmp_path, fields, rows), GRID)
    assert s.names == ["1", "2"]
    assert s.columns == {"CMYK_C": ["10", "0"], "CMYK_M": ["20", "100"]}
    assert s.report["scale"].startswith("percent")
    assert np.allclose(s.reflectance[1], 0.25)


def test_trailing_separators_are_ignored(tmp_path):
    wl = list(range(380, 740, 10))
    fields = ["SAMPLE_ID"] + [f"SPECTRAL_NM{w}" for w in wl]
    text = "ISO28178\t\t\n\t\t\nNUMBER_OF_FIELDS\t37\t\t\nBEGIN_DATA_FORMAT\t\t\n" + "\t".join(fields) + "\t\n"
    text += "END_DATA_FORMAT\t\t\nNUMBER_OF_SETS\t1\t\nBEGIN_DATA\t\n1\t" + "\t".join(["0.1"] * 36) + "\t\t\nEND_DATA\t\n"
    p = tmp_path / "trail.txt"
    p.write_text(text)
    s = read_spectra(p, GRID)
    assert s.reflectance.shape == (1, 36)


@pytest.mark.parametrize("mutate,line,message", [
    ("ragged", 11, "ragged row"),
    ("text", 10, "expected a number"),
    ("nfields", 4, "NUMBER_OF_FIELDS"),
    ("nsets", 8, "NUMBER_OF_SETS"),
])
def test_errors_name_file_and_line(tmp_path, mutate, line, message):
    wl = list(range(380, 740, 10))
    fields = ["SAMPLE_ID", "SAMPLE_NAME"] + [f"SPECTRAL_NM_{w}" for w in wl]
    rows = _flat_rows(3, wl)
    kw = {}
    if mutate == "ragged":
        rows[1] = rows[1][:-1]
    elif mutate == "text":
        rows[0][5] = "abc"
    elif mutate == "nfields":
        kw["nfields"] = 12
    elif mutate == "nsets":
        kw["sets"] = 7
    p = _cgats(tmp_path, fields, rows, **kw)
    with pytest.raises(AppearError) as exc:
        read_spectra(p, GRID)
    assert f"{p}:{line}" in str(exc.value)
    assert message in str(exc.value)


def test_missing_spectral_field_and_missing_xyz_field(tmp_path):
    p = _cgats(tmp_path, ["SAMPLE_ID", "XYZ_X", "XYZ_Y"], [["1", "1", "2"]])
    with pytest.raises(AppearError, match=rf"{p}:6: no spectral fields"):
        read_spectra(p, GRID)
    with pytest.raises(AppearError, match=rf"{p}:6: missing field XYZ_Z"):
        read_xyz(p)


def test_unclosed_blocks(tmp_path):
    p = tmp_path / "u.txt"
    p.write_text("CGATS.17\nBEGIN_DATA_FORMAT\nnm380 nm390\nEND_DATA_FORMAT\nBEGIN_DATA\n0.1 0.2\n")
    with pytest.raises(AppearError, match=rf"{p}:5: END_DATA missing"):
        read_cgats(p)


def test_writer_round_trip(tmp_path):
    fields = ["SAMPLE_NAME", "SPECTRAL_NM_380", "SPECTRAL_NM_390"]
    text = cgats_text(fields, [["a b", "0.1", "0.2"], ['q"x', "0.3", "0.4"]], [("DESCRIPTOR", "two words")])
    p = tmp_path / "w.txt"
    p.write_text(text)
    t = read_cgats(p)
    assert t.fields == fields
    assert t.rows == [["a b", "0.1", "0.2"], ['q"x', "0.3", "0.4"]]
    assert t.keyword("DESCRIPTOR") == "two words"


def test_csv_rows_and_columns_agree(tmp_path):
    wl = np.arange(400, 701, 5)
    rng = np.random.default_rng(1)
    R = rng.uniform(0.05, 0.9, (4, wl.size))
    rows = tmp_path / "rows.csv"
    rows.write_text("name," + ",".join(str(w) for w in wl) + "\n" +
                    "\n".join(f"s{i}," + ",".join(f"{v:.6f}" for v in R[i]) for i in range(4)) + "\n")
    cols = tmp_path / "cols.csv"
    cols.write_text("wavelength," + ",".join(f"s{i}" for i in range(4)) + "\n" +
                    "\n".join(f"{w}," + ",".join(f"{v:.6f}" for v in R[:, j]) for j, w in enumerate(wl)) + "\n")
    a, b = read_spectra(rows, GRID), read_spectra(cols, GRID)
    assert a.names == b.names == ["s0", "s1", "s2", "s3"]
    assert np.allclose(a.reflectance, b.reflectance)
    inside = (GRID.wavelengths >= 400) & (GRID.wavelengths <= 700)
    assert np.allclose(a.reflectance[:, inside], np.round(R[:, ::2], 6))


def test_linear_and_constant_extrapolation_closed_form():
    wl = np.arange(400, 701, 10.0)
    R = (0.2 + 0.001 * (wl - 400))[None, :]  # a straight line
    lin, rep = align_spectra(wl, R, GRID, "linear")
    assert np.allclose(lin[0], 0.2 + 0.001 * (GRID.wavelengths - 400))
    assert rep["extrapolated_nm"] == [380, 390, 710, 720, 730]
    const, _ = align_spectra(wl, R, GRID, "constant")
    assert const[0, 0] == pytest.approx(0.2) and const[0, -1] == pytest.approx(0.5)


def test_interpolation_from_finer_uneven_offsets():
    wl = np.arange(381, 731, 2.0)
    R = np.sin(wl / 50.0)[None, :] * 0.3 + 0.5
    out, rep = align_spectra(wl, R, GRID)
    assert rep["interpolated"]
    assert np.allclose(out[0, 1:], np.sin(GRID.wavelengths[1:] / 50.0) * 0.3 + 0.5, atol=2e-4)


def test_grid_that_cannot_be_aligned(tmp_path):
    p = tmp_path / "far.csv"
    p.write_text("name,800,810,820\na,0.1,0.2,0.3\n")
    with pytest.raises(AppearError, match=rf"{p}:1: .*cannot be aligned"):
        read_spectra(p, GRID)
    q = tmp_path / "dup.csv"
    q.write_text("name,400,400,420\na,0.1,0.2,0.3\n")
    with pytest.raises(AppearError, match=rf"{q}:1: .*increase"):
        read_spectra(q, GRID)


def test_xyz_scale_detection(tmp_path):
    p = tmp_path / "x.csv"
    p.write_text("SAMPLE_NAME,XYZ_X,XYZ_Y,XYZ_Z\na,0.2,0.3,0.4\nb,0.5,0.6,0.7\n")
    x = read_xyz(p)
    assert np.allclose(x.xyz[0], [20, 30, 40]) and x.names == ["a", "b"]
    assert np.allclose(read_xyz(p, "100").xyz[0], [0.2, 0.3, 0.4])


@pytest.mark.parametrize("rel,n,extrap", [
    ("aptec_pc10_pc11/APTEC_PC10_CardBoard_2023_v1_Spectral.txt", 1617, False),
    ("aptec_pc10_pc11/APTEC_PC11_CCNB_2023_v1_Spectral.txt", 1617, False),
    ("epson_p800_inkjet/experiment1-6x6_M0.txt", 680, False),
    ("epson_p800_inkjet/experiment1-9x6_M2.txt", 680, False),
    ("munsell_uef_matt/munsell_uef_matt_1269_380-780_5nm.csv", 1269, False),
    ("vrhel_krinov_sfu/vrhel_170_390-730_2nm.csv", 170, True),
    ("vrhel_krinov_sfu/krinov_191_400-650_10nm.csv", 191, True),
    ("vrhel_krinov_sfu/sfu_barnard_reflect_db_1995_380-780_4nm.csv", 1995, False),
])
def test_every_shared_file_reads(rel, n, extrap):
    s = read_spectra(shared_path("data", "spectra", rel), GRID)
    assert s.reflectance.shape == (n, 36)
    assert np.isfinite(s.reflectance).all() and s.reflectance.min() >= 0 and s.reflectance.max() < 1.2
    assert bool(s.report["extrapolated_nm"]) == extrap


def test_aptec_lab_matches_published_paper_white():
    # PROVENANCE.md: PC11 paper white is L*a*b* 89.2/1.3/-3.1 (D50, 2 deg)
    from appear_cli.colorimetry import weighting_matrix, xyz_to_lab

    s = read_spectra(shared_path("data", "spectra", "aptec_pc10_pc11", "APTEC_PC11_CCNB_2023_v1_Spectral.txt"), GRID)
    W = weighting_matrix(GRID, "D50", "2")
    lab = xyz_to_lab(s.reflectance @ W, W.sum(0))
    white = lab[np.argmax(lab[:, 0])]
    assert white == pytest.approx([89.2, 1.3, -3.1], abs=0.1)


def test_bom_and_crlf(tmp_path):
    p = tmp_path / "bom.txt"
    p.write_bytes(b"\xef\xbb\xbfCGATS.17\r\nBEGIN_DATA_FORMAT\r\nSAMPLE_ID nm380 nm390\r\nEND_DATA_FORMAT\r\n"
                  b"BEGIN_DATA\r\n1 0.1 0.2\r\nEND_DATA\r\n")
    t = read_cgats(p)
    assert t.signature == "CGATS.17" and t.fields == ["SAMPLE_ID", "nm380", "nm390"] and t.rows == [["1", "0.1", "0.2"]]
