"""Multi-processing elements against closed forms, and the safety rules of reading them."""

from __future__ import annotations

import numpy as np
import pytest

from appear_cli.errors import AppearError
from appear_cli.iccmax.mpe import Limits, parse_element, parse_mpe
from appear_cli.iccmax.xmlsafe import parse_xml_file, parse_xml_string

F = np.float32


def elem(xml, base=".", limits=None):
    return parse_element(parse_xml_string(xml), base, limits)


def curve_set(*curves):
    body = "".join(curves)
    return elem(f'<CurveSetElement InputChannels="{len(curves)}" OutputChannels="{len(curves)}">'
                f"{body}</CurveSetElement>")


def seg(ftype, params, start="-infinity", end="+infinity"):
    return (f'<FormulaSegment Start="{start}" End="{end}" FunctionType="{ftype}">'
            f'{" ".join(map(str, params))}</FormulaSegment>')


X = np.linspace(0.05, 0.95, 19).astype(F)


@pytest.mark.parametrize("ftype, params, fn", [
    (0, (2.4, 1.5, 0.1, 0.2), lambda x: (1.5 * x + 0.1) ** 2.4 + 0.2),
    (0, (1.0, 2.0, 0.0, 0.5), lambda x: 2 * x + 0.5),
    (1, (2.0, 1.5, 3.0, 0.5, 0.25), lambda x: 1.5 * np.log10(3 * x ** 2 + 0.5) + 0.25),
    (2, (1.5, 2.0, 3.0, 0.5, 0.25), lambda x: 1.5 * 2.0 ** (3 * x + 0.5) + 0.25),
    (3, (2.2, 1.5, 1.0, -0.2, 0.1), lambda x: 1.5 * np.maximum(x - 0.2, 0) ** 2.2 + 0.1),
    (4, (2.0, 1.5, 0.5, 0.25, 3.0), lambda x: 1.5 * np.log(3 * x ** 2 - 0.5) + 0.25),
    (5, (2.0, 1.5, 0.5, 0.25, 3.0, 0.75), lambda x: 0.75 * np.exp((3 * x ** 2 - 0.25) / 1.5) + 0.5),
    (6, (0.5, 2.0, 0.1, 2.0, 0.5, 1.2, 1.5),
     lambda x: 1.2 * (np.maximum(1.5 * x ** 2 - 0.1, 0) / (2.0 - 0.5 * x ** 2)) ** 0.5),
    (7, (0.5, 2.0, 0.1, 2.0, 0.5, 1.2), lambda x: 1.2 * ((0.1 + 2 * x ** 2) / (1 + 0.5 * x ** 2)) ** 0.5),
])
def test_formula_segments(ftype, params, fn):
    c = curve_set(f"<SegmentedCurve>{seg(ftype, params)}</SegmentedCurve>")
    with np.errstate(all="ignore"):
        want = fn(X.astype(np.float64))
    got = c.apply(X[:, None])[:, 0]
    ok = np.isnan(want) | np.isclose(got, want, rtol=2e-6, atol=1e-6)
    assert ok.all(), (got, want)


def test_segment_selection_and_sampled_segment():
    # y = x below 0.5 (formula), samples of 2x-0.5 on [0.5, 1] (first sample replaced by the
    # previous segment's value at 0.5), x + 0.5 above 1
    c = curve_set("<SegmentedCurve>" + seg(0, (1, 1, 0, 0), "-inf", "0.5")
                  + '<SampledSegment Start="0.5" End="1">999 0.75 1.0 1.25 1.5</SampledSegment>'
                  + seg(0, (1, 1, 0.5, 0), "1", "+inf") + "</SegmentedCurve>")
    x = np.array([-1, 0.25, 0.5, 0.5625, 0.75, 1.0, 2.0, np.inf, np.nan], dtype=F)
    got = c.apply(x[:, None])[:, 0]
    want = [-1, 0.25, 0.5, 0.625, 1.0, 1.5, 2.5, np.inf, np.nan]
    assert np.allclose(got, want, equal_nan=True)


def test_single_sampled_curve_clip_and_extend():
    s = "0 0.25 0.5 0.75 1"
    clip = curve_set(f'<SingleSampledCurve FirstEntry="0" LastEntry="2" ExtensionType="0">{s}</SingleSampledCurve>')
    ext = curve_set(f'<SingleSampledCurve FirstEntry="0" LastEntry="2" ExtensionType="1">{s}</SingleSampledCurve>')
    x = np.array([-1, 0, 0.25, 1.0, 1.9, 2, 3], dtype=F)[:, None]
    assert np.allclose(clip.apply(x)[:, 0], [0, 0, 0.125, 0.5, 0.95, 1, 1])
    assert np.allclose(ext.apply(x)[:, 0], [-0.5, 0, 0.125, 0.5, 0.95, 1, 1.5])
    u16 = curve_set('<SingleSampledCurve FirstEntry="0" LastEntry="1" StorageType="2">0 0.3333333</SingleSampledCurve>')
    assert u16.apply(np.array([[1.0]]))[0, 0] == F(round(0.3333333 * 65535) / 65535)


def test_duplicate_curve_and_count_errors():
    c = curve_set(f"<SegmentedCurve>{seg(0, (1, 2, 0, 0))}</SegmentedCurve>", '<DuplicateCurve Index="0"/>')
    assert c.apply(np.array([[1.0, 2.0]])).tolist() == [[2.0, 4.0]]
    with pytest.raises(AppearError, match="curves for 2 channels"):
        elem(f'<CurveSetElement InputChannels="2" OutputChannels="2"><SegmentedCurve>{seg(0, (1, 1, 0, 0))}'
             "</SegmentedCurve></CurveSetElement>")
    with pytest.raises(AppearError, match="FunctionType 9"):
        curve_set(f"<SegmentedCurve>{seg(9, (1, 1, 0, 0))}</SegmentedCurve>")


def test_matrix_with_offset_and_reference_order():
    m = elem('<MatrixElement InputChannels="2" OutputChannels="3"><MatrixData>1 2 3 4 5 6</MatrixData>'
             "<ConstantData>0.5 0 -1</ConstantData></MatrixElement>")
    assert m.apply(np.array([[1.0, 1.0]])).tolist() == [[3.5, 7, 10]]
    rng = np.random.default_rng(5)
    M = rng.normal(size=(3, 3)).astype(F)
    x = rng.normal(size=(50, 3)).astype(F)
    e = elem('<MatrixElement InputChannels="3" OutputChannels="3"><MatrixData>'
             + " ".join(repr(float(v)) for v in M.ravel()) + "</MatrixData></MatrixElement>")
    want = ((M[:, 0] * x[:, :1] + M[:, 1] * x[:, 1:2]) + M[:, 2] * x[:, 2:3]).astype(F)
    assert np.array_equal(e.apply(x), want)                 # float32, left to right
    with pytest.raises(AppearError, match="at most 6"):
        elem('<MatrixElement InputChannels="2" OutputChannels="3"><MatrixData>1 2 3 4 5 6 7</MatrixData></MatrixElement>')


def clut_xml(grid, values, n_out, tag="CLutElement", extra=""):
    return (f'<{tag} InputChannels="{len(grid)}" OutputChannels="{n_out}"{extra}>'
            f'<GridPoints>{" ".join(map(str, grid))}</GridPoints>'
            f'<TableData>{" ".join(repr(float(v)) for v in values)}</TableData></{tag}>')


def linear_table(grid, coef):
    axes = [np.linspace(0, 1, g) for g in grid]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, len(grid))   # first input slowest
    return pts @ np.asarray(coef).T


@pytest.mark.parametrize("grid", [(5,), (3, 4), (3, 3, 5), (2, 3, 2, 3), (2, 2, 2, 2, 2, 2, 2)])
def test_clut_reproduces_linear_functions(grid):
    rng = np.random.default_rng(len(grid))
    coef = rng.normal(size=(2, len(grid)))
    e = elem(clut_xml(grid, linear_table(grid, coef).ravel(), 2))
    x = rng.uniform(0, 1, size=(200, len(grid)))
    assert np.allclose(e.apply(x), x @ coef.T, atol=2e-6)
    # inputs outside [0, 1] are clipped, NaN gives NaN (never out of bounds)
    far = np.full((1, len(grid)), 7.0)
    assert np.allclose(e.apply(far), np.ones((1, len(grid))) @ coef.T, atol=2e-6)
    assert np.isnan(e.apply(np.full((1, len(grid)), np.nan))).all()


@pytest.mark.parametrize("grid", [(4,), (3, 5), (4, 3, 5), (3, 4, 2, 5), (2, 3, 2, 2, 3)])
def test_clut_nlinear_sums_corners_in_the_reference_order(grid):
    """Bit for bit the reference's InterpND: for each corner (first input = least significant
    bit) the weight is the product of the fractions or their complements, last input first,
    in float32; corners added in order into a float32 sum starting at 0."""
    rng = np.random.default_rng(len(grid))
    n_out = 3
    table = rng.standard_normal(int(np.prod(grid)) * n_out).astype(F)
    table[:4] = -0.0
    e = elem(clut_xml(grid, table, n_out))
    x = rng.uniform(-0.1, 1.1, size=(3000, len(grid))).astype(F)
    x[:40] = np.round(x[:40] * 2) / 2          # grid points, 0, 1: exact fractions
    x[40:45] = np.nan
    got = e.apply(x)
    t = table.reshape(-1, n_out)
    strides = [int(np.prod(grid[k + 1:])) for k in range(len(grid))]
    want = np.zeros_like(got)
    for p, v in enumerate(x):
        if np.isnan(v).any():
            want[p] = np.nan
            continue
        base, fr = 0, []
        for k, g in enumerate(grid):
            u = F(min(max(v[k], F(0)), F(1))) * F(g - 1)
            i = min(int(np.floor(u)), g - 2)
            fr.append(F(1) if int(np.floor(u)) >= g - 1 else F(u - F(i)))
            base += i * strides[k]
        acc = np.zeros(n_out, dtype=F)
        for corner in range(1 << len(grid)):
            w, off = None, 0
            for k in range(len(grid) - 1, -1, -1):
                bit = (corner >> k) & 1
                f = fr[k] if bit else F(F(1) - fr[k])
                w = f if w is None else F(w * f)
                off += bit * strides[k]
            acc = (acc + t[base + off] * w).astype(F)
        want[p] = acc
    assert np.array_equal(np.isnan(got), np.isnan(want))
    ok = ~np.isnan(want)
    assert np.array_equal(got[ok].view(np.uint32), want[ok].view(np.uint32))


def test_clut_tetrahedral_on_linear_function():
    grid = (3, 3, 3)
    coef = np.array([[0.2, -1.0, 0.7]])
    e = elem(clut_xml(grid, linear_table(grid, coef).ravel(), 1))
    e.set_interpolation("tetrahedral")
    with pytest.raises(AppearError, match="unknown CLUT interpolation"):
        e.set_interpolation("cubic")
    x = np.random.default_rng(2).uniform(0, 1, size=(100, 3))
    assert np.allclose(e.apply(x), x @ coef.T, atol=2e-6)


def test_clut_caps_before_allocation():
    with pytest.raises(AppearError, match="exceeds the cap"):
        elem(clut_xml((255, 255, 255, 255), [], 3), limits=Limits(max_clut_values=10 ** 6))
    with pytest.raises(AppearError, match="TableData has 3 values"):
        elem(clut_xml((2, 2), [1, 2, 3], 1))
    with pytest.raises(AppearError, match="grid sizes"):
        elem(clut_xml((1, 2), [1, 2], 1))


def test_ext_clut_float16_storage():
    e = elem(clut_xml((2,), [0.1, 0.3333], 1, "ExtCLutElement", ' StorageType="1"'))
    assert e.apply(np.array([[1.0]]))[0, 0] == F(np.float16(0.3333))


def test_ext_clut_float16_ties_round_as_icFtoF16():
    """A value half-way between two float16 values is stored by the reference's icFtoF16
    one step away from zero (numpy rounds it to even): 1 + 2^-11 lies between 1 and
    1 + 2^-10, -(2 + 2^-10) between -2 and -(2 + 2^-9), 2^-25 between 0 and 2^-24."""
    from appear_cli.iccmax.float16 import round_f16

    ties = [1 + 2 ** -11, -(2 + 2 ** -10), 2 ** -25, 0.25 + 2 ** -13]
    want = [1 + 2 ** -10, -(2 + 2 ** -9), 2 ** -24, 0.25 + 2 ** -12]
    assert [float(np.float16(t)) for t in ties] != want          # numpy: ties to even
    e = elem(clut_xml((4,), ties, 1, "ExtCLutElement", ' StorageType="1"'))
    out = e.apply(np.array([[0.0], [1 / 3], [2 / 3], [1.0]]))[:, 0]
    assert out.tolist() == [float(F(w)) for w in want]
    # every tie between consecutive finite float16 values, both signs: away from zero
    lo = np.arange(0, 0x7BFF, dtype=np.uint16).view(np.float16).astype(np.float64)
    hi = np.arange(1, 0x7C00, dtype=np.uint16).view(np.float16).astype(np.float64)
    mid = ((lo + hi) / 2).astype(np.float32)                     # exact in float32
    assert np.array_equal(round_f16(mid), hi.astype(np.float32))
    assert np.array_equal(round_f16(-mid), -hi.astype(np.float32))
    # values that are not ties round to the nearest, as numpy does
    x = np.random.default_rng(7).standard_normal(50000).astype(np.float32) * 300
    x = x[~np.isin(x, mid) & ~np.isin(-x, mid)]
    assert np.array_equal(round_f16(x), x.astype(np.float16).astype(np.float32))


def test_invert_matrix_is_icMatrixInvert3x3_in_float32():
    from appear_cli.iccmax.mpe.matrix import invert3x3

    m = [0.63695805, 0.14461690, 0.16888098, 0.26270021, 0.67799807, 0.05930172,
         0.0, 0.02807269, 1.06098506]
    e = elem('<MatrixElement InputChannels="3" OutputChannels="3"><MatrixData '
             f'InvertMatrix="true">{" ".join(map(str, m))}</MatrixData></MatrixElement>')
    inv = invert3x3(m)
    assert np.array_equal(e.matrix.ravel(), inv)
    f64 = np.linalg.inv(np.asarray(m, dtype=F).astype(np.float64).reshape(3, 3))
    assert np.allclose(inv.reshape(3, 3), f64, rtol=1e-6, atol=0)      # an inverse ...
    assert not np.array_equal(inv, f64.astype(F).ravel())              # ... not float64's
    assert invert3x3([1, 2, 3, 2, 4, 6, 0, 0, 1]) is None              # singular
    with pytest.raises(AppearError, match="cannot be inverted"):
        elem('<MatrixElement InputChannels="3" OutputChannels="3"><MatrixData '
             'InvertMatrix="true">1 2 3 2 4 6 0 0 1</MatrixData></MatrixElement>')
    with pytest.raises(AppearError, match="3 x 3 matrices only"):
        elem('<MatrixElement InputChannels="2" OutputChannels="2"><MatrixData '
             'InvertMatrix="true">1 0 0 1</MatrixData></MatrixElement>')


def test_tint_array():
    t = elem('<TintArrayElement InputChannels="1" OutputChannels="2"><float32NumberType><Data>'
             "0 10 1 20 3 40</Data></float32NumberType></TintArrayElement>")
    x = np.array([[-1], [0], [0.25], [0.5], [1], [2], [np.nan]], dtype=F)
    got = t.apply(x)
    want = [[0, 10], [0, 10], [0.5, 15], [1, 20], [3, 40], [3, 40], [np.nan, np.nan]]
    assert np.allclose(got, want, equal_nan=True)


def test_tint_array_float16_ties_round_as_icFtoF16():
    t = elem('<TintArrayElement InputChannels="1" OutputChannels="1"><float16NumberType><Data>'
             f"{1 + 2 ** -11!r} {-(2 + 2 ** -10)!r}</Data></float16NumberType></TintArrayElement>")
    got = t.apply(np.array([[0.0], [1.0]], dtype=F))[:, 0]
    assert got.tolist() == [1 + 2 ** -10, -(2 + 2 ** -9)]      # numpy gives 1 and -2


CAM = ('<{tag} InputChannels="3" OutputChannels="3"><ColorAppearanceParams><WhitePoint>'
       '<XYZNumber X="0.9642" Y="1.0000" Z="0.8249"/></WhitePoint><Luminance>500.0</Luminance>'
       "<BackgroundLuminance>20.0</BackgroundLuminance><ImpactSurround>0.69</ImpactSurround>"
       "<ChromaticInductionFactor>1.00</ChromaticInductionFactor><AdaptationFactor>1.00</AdaptationFactor>"
       "</ColorAppearanceParams></{tag}>")


def test_cam_round_trip_and_white():
    fwd = elem(CAM.format(tag="XYZToJabElement"))
    inv = elem(CAM.format(tag="JabToXYZElement"))
    rng = np.random.default_rng(4)
    white = np.array([0.9642, 1.0, 0.8249])
    xyz = white * rng.uniform(0.05, 0.9, size=(100, 1)) * rng.uniform(0.9, 1.1, size=(100, 3))
    back = inv.apply(fwd.apply(xyz))                 # inside the HPE triangle: invertible
    assert np.max(np.abs(back - xyz)) < 1e-3
    jab_white = fwd.apply(np.array([[0.9642, 1.0, 0.8249]]))[0]
    assert abs(jab_white[0] - 100) < 1e-3 and np.hypot(*jab_white[1:]) < 0.1


CAM_AT = CAM.replace("<Luminance>500.0", "<Luminance>{La}").replace(
    "<BackgroundLuminance>20.0", "<BackgroundLuminance>{Yb}")


@pytest.mark.parametrize("La, Yb", [(0, 20), (500, 0), (0, 0), (-1, 20), (500, -5)])
def test_cam_degenerate_viewing_conditions_give_nan_as_the_reference(La, Yb):
    """A luminance or background luminance of 0 (or below): the reference accepts the element
    and computes with IEEE arithmetic (0.725 / pow(0, 0.2) is inf, pow of a negative base NaN);
    its iccApplyNamedCmm prints NaN for every output of such an element
    (tests/test_binary_reftools.py compares with it when the tools are present). No
    ZeroDivisionError, no warning escapes."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for tag in ("XYZToJabElement", "JabToXYZElement"):
            e = elem(CAM_AT.format(tag=tag, La=La, Yb=Yb))
            out = e.apply(np.array([[0.5, 0.5, 0.5], [0.2, 0.7, 0.1], [0.9642, 1, 0.8249]]))
            assert np.isnan(out).all(), (tag, out)
    ok = elem(CAM_AT.format(tag="XYZToJabElement", La=500.0, Yb=20.0))
    assert np.isfinite(ok.apply(np.array([[0.5, 0.5, 0.5]]))).all()


def test_emission_matrix_against_direct_integration():
    steps = 5
    obs = np.array([[0.1, 0.5, 1.0, 0.5, 0.1], [0.2, 0.6, 1.0, 0.6, 0.2], [1.0, 0.5, 0.1, 0.0, 0.0]])
    white = np.array([1.0, 1.0, 1.0, 1.0, 1.0])
    prim = np.array([[0.0, 0.0, 0.1, 0.5, 0.4], [0.0, 0.3, 0.6, 0.1, 0.0], [0.6, 0.3, 0.1, 0, 0]])
    xml = ("<IccProfile><Tags><spectralViewingConditionsType><ObserverFuncs start=\"400\" end=\"800\" "
           f'steps="{steps}">{" ".join(map(str, obs.ravel()))}</ObserverFuncs></spectralViewingConditionsType>'
           '<multiProcessElementType><MultiProcessElements InputChannels="3" OutputChannels="3">'
           '<EmissionMatrixElement InputChannels="3" OutputChannels="3"><Wavelengths start="400" end="800" steps="5"/>'
           f'<WhiteData>{" ".join(map(str, white))}</WhiteData><MatrixData>{" ".join(map(str, prim.ravel()))}</MatrixData>'
           "</EmissionMatrixElement></MultiProcessElements></multiProcessElementType></Tags></IccProfile>")
    root = parse_xml_string(xml)
    chain = parse_mpe(root.find(".//multiProcessElementType"), ".")
    k = obs[1] @ white
    want = (obs / k) @ prim.T                    # columns: XYZ of each primary
    rgb = np.array([[1.0, 0, 0], [0.2, 0.5, 0.3]])
    assert np.allclose(chain.apply(rgb), rgb @ want.T, atol=1e-6)


def test_xml_entities_are_not_expanded(tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("1 2 3")
    xml = (f'<?xml version="1.0"?><!DOCTYPE m [<!ENTITY x SYSTEM "file://{secret}">]>'
           '<MatrixElement InputChannels="1" OutputChannels="1"><MatrixData>&x;</MatrixData></MatrixElement>')
    with pytest.raises(AppearError, match="bad number '&x;'"):   # the entity stayed unexpanded
        elem(xml)


def test_data_files_stay_inside_the_profile_folder(tmp_path):
    inner = tmp_path / "profile"
    inner.mkdir()
    (tmp_path / "outside.txt").write_text("0 1")
    (inner / "tab.txt").write_text("0 0.5")
    xml = ('<CurveSetElement InputChannels="1" OutputChannels="1"><SingleSampledCurve FirstEntry="0" '
           'LastEntry="1" Filename="{}" Format="text"/></CurveSetElement>')
    ok = elem(xml.format("tab.txt"), inner)
    assert ok.apply(np.array([[1.0]]))[0, 0] == 0.5
    with pytest.raises(AppearError, match="outside the profile's folder"):
        elem(xml.format("../outside.txt"), inner)
    with pytest.raises(AppearError, match="not found"):
        elem(xml.format("nothere.txt"), inner)


def test_calculator_imports_variables_macros(tmp_path):
    (tmp_path / "lib.xml").write_text(
        '<IccCalcImport><Variables><Declare Name="acc"/></Variables>'
        '<Macros><Macro Name="twice">2 mul</Macro></Macros>'
        '<SubElements><MatrixElement Name="neg" InputChannels="1" OutputChannels="1"><MatrixData>-1</MatrixData>'
        "</MatrixElement></SubElements></IccCalcImport>")
    xml = ('<CalculatorElement InputChannels="2" OutputChannels="3" InputNames="a b" OutputNames="x y[2]">'
           '<Imports><Import Filename="lib.xml"/></Imports>'
           '<Variables><Declare Name="pair">p q</Declare></Variables>'
           '<Macros><Macro Name="scale" Local="t">tput{@t} tget{@t} call{twice}</Macro></Macros>'
           "<MainFunction>{ in{a} call{scale} tput{acc} in{b} tput{pair.q} tget{acc} mtx{neg} out{x} "
           "tget{pair} out{y} }</MainFunction></CalculatorElement>")
    e = elem(xml, tmp_path)
    assert e.apply(np.array([[3.0, 5.0]])).tolist() == [[-6.0, 0.0, 5.0]]
    sub = tmp_path / "sub"
    sub.mkdir()
    with pytest.raises(AppearError, match="outside"):          # ../lib.xml from sub/
        elem(xml.replace("lib.xml", "../lib.xml"), sub)


def test_conformance_profiles_all_parse():
    from tests.conftest import shared_path

    root_dir = shared_path("iccmax-conformance", "profiles")
    n = 0
    for folder in ("Calc", "CalcTest", "Display", "mcs"):
        for path in sorted((root_dir / folder).rglob("*.xml")):
            root = parse_xml_file(path)
            if root.tag != "IccProfile" or "invalid" in path.parts:
                continue
            for tag in root.iter("multiProcessElementType"):
                parse_mpe(tag, path.parent)
                n += 1
    assert n > 40
