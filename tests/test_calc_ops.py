"""Each family of calculator operations on calcExercizeOps's edge values, compared with
closed forms computed independently with numpy (float32 arithmetic; libm functions in
double rounded to float32, as glibc's correctly rounded float functions give)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from appear_cli.iccmax.mpe.calculator import calculator_from_text

F = np.float32
EDGE = np.array([np.nan, np.inf, -np.inf, -1000.5, 1000.5, -1.0, 0.0, 1.0], dtype=F)
PAIRS = np.array(list(itertools.product(EDGE, EDGE)), dtype=F)          # 64 x 2


def run(function, x, n_in, n_out, env=None):
    return calculator_from_text(function, n_in, n_out).apply(x, env=env)


def same(a, b):
    a = np.asarray(a, dtype=F)
    b = np.asarray(b, dtype=F)
    both_nan = np.isnan(a) & np.isnan(b)
    return bool(np.all(both_nan | (a == b)))


def f64(fn):
    def g(x):
        with np.errstate(all="ignore"):
            return fn(x.astype(np.float64)).astype(F)
    return g


def c_int(x):
    """(int)x on x86: truncation, invalid -> INT_MIN."""
    x = x.astype(np.float64)
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(x) & (np.abs(x) < 2 ** 31)
    return np.where(ok, np.trunc(np.where(ok, x, 0)), -2.0 ** 31)


UNARY = {
    "sq": lambda x: x * x,
    "sqrt": lambda x: np.sqrt(x),
    "cb": lambda x: x * x * x,
    "cbrt": f64(np.cbrt),
    "abs": lambda x: np.where(x < 0, -x, x),
    "neg": lambda x: -x,
    "sign": lambda x: np.where(x < 0, -1, np.where(x > 0, 1, 0)).astype(F),
    "flor": np.floor,
    "ceil": np.ceil,
    "trnc": lambda x: c_int(x).astype(F),
    "rond": lambda x: np.where(x < 0, c_int(x.astype(np.float64) - 0.5),
                               c_int(x.astype(np.float64) + 0.5)).astype(F),
    "exp": f64(np.exp), "log": f64(np.log10), "ln": f64(np.log),
    "sin": f64(np.sin), "cos": f64(np.cos), "tan": f64(np.tan),
    "asin": f64(np.arcsin), "acos": f64(np.arccos), "atan": f64(np.arctan),
    "not": lambda x: np.where(x >= 0.5, 0, 1).astype(F),
    "rnum": lambda x: np.where(np.isinf(x) | np.isnan(x), 0, 1).astype(F),
}


@pytest.mark.parametrize("op", sorted(UNARY))
def test_unary(op):
    with np.errstate(all="ignore"):
        want = UNARY[op](EDGE.copy())
    got = run(f"{{ in(0) {op} out(0) }}", EDGE[:, None], 1, 1)[:, 0]
    assert same(got, want), (op, got, want)


BINARY = {
    "add": lambda a, b: a + b, "sub": lambda a, b: a - b, "mul": lambda a, b: a * b,
    "div": lambda a, b: a / b,
    "pow": lambda a, b: np.power(a.astype(np.float64), b.astype(np.float64)).astype(F),
    "mod": lambda a, b: (a - c_int(a / b).astype(F) * b).astype(F),
    "atn2": lambda a, b: np.arctan2(b.astype(np.float64), a.astype(np.float64)).astype(F),
    "lt": lambda a, b: (a < b).astype(F), "le": lambda a, b: (a <= b).astype(F),
    "gt": lambda a, b: (a > b).astype(F), "ge": lambda a, b: (a >= b).astype(F),
    "eq": lambda a, b: ((a == b) | (np.isnan(a) & np.isnan(b))).astype(F),
    "neq": lambda a, b: ~((a == b) | (np.isnan(a) & np.isnan(b))) * F(1),
    "near": lambda a, b: (np.abs((a - b).astype(np.float64)) < 1e-5).astype(F),
    "vmin": lambda a, b: np.where(a < b, a, b), "vmax": lambda a, b: np.where(a > b, a, b),
    "vand": lambda a, b: ((a >= 0.5) & (b >= 0.5)).astype(F),
    "vor": lambda a, b: ((a >= 0.5) | (b >= 0.5)).astype(F),
}


@pytest.mark.parametrize("op", sorted(BINARY))
def test_binary_all_pairs(op):
    a, b = PAIRS[:, 0].copy(), PAIRS[:, 1].copy()
    with np.errstate(all="ignore"):
        want = BINARY[op](a, b)
    got = run(f"{{ in(0,2) {op} out(0) }}", PAIRS, 2, 1)[:, 0]
    assert same(got, want), (op, got, want)


def test_vector_forms_act_on_n_pairs():
    x = np.array([[1, 2, 3, 10, 20, 30]], dtype=F)
    assert run("{ in(0,6) add(3) out(0,3) }", x, 6, 3).tolist() == [[11, 22, 33]]
    assert run("{ in(0,6) sub[3] out(0,3) }", x, 6, 3).tolist() == [[-9, -18, -27]]
    assert run("{ in(0,3) 2 gama(3) out(0,3) }", x[:, :3], 3, 3).tolist() == [[1, 4, 9]]
    assert run("{ in(0,3) 0.5 sadd(3) 2 smul(3) 1 ssub(3) 4 sdiv(3) out(0,3) }",
               x[:, :3], 3, 3).tolist() == [[0.5, 1.0, 1.5]]


def test_scalar_gamma_general_exponent():
    x = np.array([[0.2, 0.5, 0.9]], dtype=F)
    got = run("{ in(0,3) 2.19921875 gama(3) out(0,3) }", x, 3, 3)
    want = np.power(x.astype(np.float64), np.float64(F(2.19921875))).astype(F)
    assert same(got, want)


@pytest.mark.parametrize("op, fn", [
    ("sum", lambda v: v[0] + v[1] + v[2]), ("prod", lambda v: v[0] * v[1] * v[2]),
])
def test_sequence_left_to_right_float32(op, fn):
    rng = np.random.default_rng(3)
    x = rng.normal(size=(1000, 3)).astype(F) * F(1000)
    got = run(f"{{ in(0,3) {op}(3) out(0) }}", x, 3, 1)[:, 0]
    want = fn(x.T)
    assert same(got, want)


def test_min_max_nan_rules():
    # two operands: a < b ? a : b ; more: running comparison keeping the first
    x = np.array([[np.nan, 1], [1, np.nan]], dtype=F)
    assert same(run("{ in(0,2) min out(0) }", x, 2, 1)[:, 0], [1, np.nan])
    assert same(run("{ in(0,2) max out(0) }", x, 2, 1)[:, 0], [1, np.nan])
    y = np.array([[np.nan, 1, 2], [3, np.nan, 1]], dtype=F)
    assert same(run("{ in(0,3) min(3) out(0) }", y, 3, 1)[:, 0], [np.nan, 1])
    assert same(run("{ in(0,3) max(3) out(0) }", y, 3, 1)[:, 0], [np.nan, 3])


def test_and_or_nan_rules():
    x = np.array([[np.nan, np.nan, np.nan], [np.nan, np.nan, -np.inf], [1, 1, 0.5]], dtype=F)
    assert run("{ in(0,3) and(3) out(0) }", x, 3, 1)[:, 0].tolist() == [1, 0, 1]
    assert run("{ in(0,3) or(3) out(0) }", x, 3, 1)[:, 0].tolist() == [0, 0, 1]


def test_stack_operations():
    x = np.array([[1, 2, 3, 4]], dtype=F)
    assert run("{ in(0,4) copy(2,2) out(0,8) }", x, 4, 8).tolist() == [[1, 2, 3, 4, 3, 4, 3, 4]]
    assert run("{ in(0,4) posd(3,2) out(0,6) }", x, 4, 6).tolist() == [[1, 2, 3, 4, 2, 2]]
    assert run("{ in(0,4) flip(3) out(0,4) }", x, 4, 4).tolist() == [[1, 4, 3, 2]]
    assert run("{ in(0,4) rotl(4,1) out(0,4) }", x, 4, 4).tolist() == [[2, 3, 4, 1]]
    assert run("{ in(0,4) rotr(4,1) out(0,4) }", x, 4, 4).tolist() == [[4, 1, 2, 3]]
    assert run("{ in(0,4) pop(2) out(0,2) }", x, 4, 2).tolist() == [[1, 2]]
    m = np.array([[1, 2, 3, 4, 5, 6]], dtype=F)
    assert run("{ in(0,6) tran(2,3) out(0,6) }", m, 6, 6).tolist() == [[1, 4, 2, 5, 3, 6]]


def test_solve_3x3_and_singular():
    M = np.array([[2, 1, 0], [1, 3, 1], [0, 1, 4]], dtype=np.float64)
    xs = np.array([1.0, -2.0, 0.5])
    y = M @ xs
    inp = np.concatenate([M.ravel(), y])[None, :]
    got = run("{ in(0,12) solv(3,3) out(0,4) }", inp, 12, 4)[0]
    assert np.allclose(got[:3], xs, atol=1e-5) and got[3] == 1
    sing = np.concatenate([np.ones(9), y])[None, :]
    assert run("{ in(0,12) solv(3,3) out(0,4) }", sing, 12, 4)[0].tolist() == [0, 0, 0, 0]


def test_polar_and_lab():
    x = np.array([[3, 4]], dtype=F)
    r, h = run("{ in(0,2) ctop out(0,2) }", x, 2, 2)[0]
    assert r == 5 and abs(h - np.degrees(np.arctan2(4, 3))) < 1e-4
    back = run("{ in(0,2) ctop ptoc out(0,2) }", x, 2, 2)[0]
    assert np.allclose(back, [3, 4], atol=1e-5)
    xyz = np.array([[0.5, 0.4, 0.3]], dtype=F)       # already relative to the white
    lab = run("{ in(0,3) tLab out(0,3) }", xyz, 3, 3)[0]
    fx, fy, fz = np.cbrt(xyz[0].astype(np.float64))
    assert np.allclose(lab, [116 * fy - 16, 500 * (fx - fy), 200 * (fy - fz)], atol=1e-4)
    assert np.allclose(run("{ in(0,3) tLab tXYZ out(0,3) }", xyz, 3, 3)[0], xyz[0], atol=1e-6)


def test_constants_and_temporaries():
    out = run("{ pi +INF -INF NaN 0.1 out(0,5) }", np.zeros((1, 1)), 1, 5)[0]
    assert out[0] == F(np.pi) and out[1] == np.inf and out[2] == -np.inf and np.isnan(out[3])
    assert out[4] == F(0.1)                               # double parsed, then float32
    x = np.array([[5, 7]], dtype=F)
    assert run("{ in(0,2) tput(10,2) tget(11) tget(10) tsav(3) out(0,2) }", x, 2, 2).tolist() == [[7, 5]]
    assert run("{ tget[60000,2] out(0,2) }", x, 2, 2).tolist() == [[0, 0]]   # zero at start


def test_env_variables():
    f = "{ env(tI) env(true) env(ndef) env(xx) env(01020304) out(0,10) }"
    got = run(f, np.zeros((2, 1)), 1, 10, env={"tI": 30.0, "01020304": 2.5})
    assert got[0].tolist() == [30, 1, 1, 1, 0, 0, 0, 0, 2.5, 1]


def test_conditionals_per_pixel():
    got = run("{ in(0) if { 1 } else { 2 } out(0) }", EDGE[:, None], 1, 1)[:, 0]
    assert got.tolist() == np.where(EDGE >= 0.5, 1, 2).tolist()
    got = run("{ in(0) sel case { 0 } case { 1 } dflt { 10 } out(0) }", EDGE[:, None], 1, 1)[:, 0]
    assert got.tolist() == [10, 10, 10, 10, 10, 10, 0, 1]
    x = np.array([[0.49], [0.5], [1.49], [1.5], [-0.4], [-0.6]], dtype=F)
    got = run("{ in(0) sel case { 0 } case { 1 } dflt { 10 } out(0) }", x, 1, 1)[:, 0]
    assert got.tolist() == [0, 1, 1, 10, 0, 10]


def test_branches_leaving_different_depths():
    # the reference validates with the minimum depth; each pixel keeps its own stack
    x = np.array([[0.0], [1.0], [0.0], [1.0]], dtype=F)
    got = run("{ in(0) if { 7 8 } else { 9 } out(0) }", x, 1, 1)[:, 0]
    assert got.tolist() == [9, 8, 9, 8]
    # a sel without dflt leaves the stack short for unmatched pixels: the reference fails
    # those pixels (all outputs -1)
    got = run("{ in(0) sel case { 1 } out(0) }", np.array([[0.0], [3.0]], dtype=F), 1, 1)[:, 0]
    assert got.tolist() == [1, -1]


def test_blocks_and_pixels_agree():
    rng = np.random.default_rng(0)
    x = rng.uniform(-1, 2, size=(70000, 3)).astype(F)
    f = ("{ in(0,3) tput(0,3) tget(0) 0.5 gt if { tget(1) sin tget(2) } else { tget(2) 2 gama tget(1) } "
         "mul tget(0) sel case { 1 } case { 2 } dflt { 3 } out(0,2) }")
    e = calculator_from_text(f, 3, 2)
    assert e.program.block < len(x)                      # several blocks
    whole = e.apply(x)
    single = np.concatenate([e.apply(x[i:i + 1]) for i in range(0, 70000, 997)])
    assert same(whole[::997], single)


def test_one_op_table_entry_adds_an_operation(monkeypatch):
    """The parser, validator, runtime and tracer all read the op table: one entry is a new
    operation (here 'twic', x -> 2x on n values)."""
    from appear_cli.iccmax.calc import kernels as K
    from appear_cli.iccmax.calc.ops import OPS, OpDef
    from appear_cli.iccmax.calc.trace import trace

    def k_twice(op, ctx):
        c = op.v1 + 1

        def f(st, d):
            st.S[d - c:d] *= F(2.0)
            return d
        return f

    base = OPS["neg"]
    monkeypatch.setitem(OPS, "twic", OpDef("twic", "unary", base.form, base.used, base.pushed,
                                           base.describe, k_twice))
    e = calculator_from_text("{ in(0,2) twic[2] out(0,2) }", 2, 2)
    assert e.apply(np.array([[1.5, -4.0]], dtype=F)).tolist() == [[3.0, -8.0]]
    assert trace(e, [[1.5, -4.0]])[2] == ";       twic[2]     3 -8"
    with pytest.raises(Exception, match="underflow"):
        calculator_from_text("{ in(0) twic[2] out(0,2) }", 1, 2)
    assert "twic" not in K.UNARY_FUNCS


def test_op_table_is_complete():
    from appear_cli.iccmax.calc.ops import CONTROL, OPS, Op
    for name, d in OPS.items():
        assert d.name == name
        op = Op(name, v1=1, v2=1)
        assert isinstance(d.describe(op), str) and d.used(op, []) >= 0 and d.pushed(op, []) >= 0
        if name not in CONTROL and name != "data":
            assert d.kernel is not None and d.form is not None, name


@pytest.mark.parametrize("function", ["{ in(0) 0.5 gama out(0) }", "{ in(0) 0.5 pow out(0) }",
                                      "{ in(0) in(0) in(0) 0.5 gama(3) out(0) }"])
def test_power_of_minus_infinity_and_minus_zero_as_c(function):
    # C's pow: pow(-inf, 0.5) = +inf, pow(-0, 0.5) = +0 (numpy's scalar-exponent power takes
    # sqrt: NaN and -0), the same for one pixel and for a block
    x = np.array([[-np.inf], [-0.0], [4.0]], dtype=F)
    e = calculator_from_text(function, 1, 1)
    want = np.array([np.inf, 0.0, 2.0], dtype=F)
    for got in (e.apply(x)[:, 0], np.concatenate([e.apply(x[i:i + 1])[:, 0] for i in range(3)])):
        assert got.view(np.uint32).tolist() == want.view(np.uint32).tolist()
