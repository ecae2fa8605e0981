"""The one-stage pipeline of a chain (issue #17 item 2) and the threaded TIFF runner (#12).

Independent references: the profiles' element chains applied one by one through the
engine's public ``Element.apply`` (not the pipeline), the conformance kit's recorded
outputs, and tifffile reading the written images.
"""

from __future__ import annotations

import numpy as np
import pytest
import tifffile
from click.testing import CliRunner

from appear_cli.cli import main
from appear_cli.iccmax import pcs
from appear_cli.iccmax.cmm import Chain, Link, apply_profiles
from appear_cli.iccmax.cmm.connect import connect
from appear_cli.iccmax.cmm.pipeline import (CastStage, ElementStage, Pipeline, StepStage,
                                            optimise)
from appear_cli.io import tiff

ROOT = __import__("pathlib").Path(__file__).resolve().parent.parent
GOLDEN = ROOT / "fixtures" / "golden"


def _ward_inputs(n, seed=5):
    rng = np.random.default_rng(seed)
    return np.concatenate([rng.uniform(0.05, 0.8, (n, 3)), rng.uniform(0, 0.3, (n, 1)),
                           rng.uniform(0.05, 0.5, (n, 1))], axis=1).astype(np.float32)


def _ward_chain(tI=30.0, tR=10.0):
    return Chain([Link(GOLDEN / "mid-ward.xml"),
                  Link(GOLDEN / "mvis-ward.xml", env={"tI": tI, "tR": tR})])


def test_pass_through_calculator_is_dropped_and_results_equal_the_elements():
    chain = _ward_chain()
    mid, mvis = chain.xforms
    a2m0 = mid.chain.elements[0]
    assert a2m0.ops and [op.sig for op in a2m0.ops] == ["in", "out"]
    elements = [s.element for s in chain.stages if isinstance(s, ElementStage)]
    assert a2m0 not in elements                     # the identity calculator is gone
    assert elements == list(mvis.chain.elements)    # the MVIS rendering is all that runs
    x = _ward_inputs(3000)
    # independent: the element chains through the engine's own apply, the route by hand
    m = mid.chain.apply(x)
    names_mid, names_mvis = mid.profile.channel_names("mcta"), mvis.profile.channel_names("mcta")
    routed = np.stack([m[:, names_mid.index(n)] for n in names_mvis], axis=1)
    want = pcs.xyz_to_internal(mvis.chain.apply(routed, env={"tI": 30.0, "tR": 10.0}))
    got = chain.apply_internal(x)
    assert got.dtype == want.dtype and np.array_equal(got, want)


def test_optimised_pipeline_equals_the_unoptimised_stage_list():
    chain = _ward_chain(tI=45.0, tR=-20.0)
    raw = connect(chain.xforms, "")
    assert len(chain.stages) < len(raw)
    x = _ward_inputs(777, seed=9)
    slow = Pipeline(raw, 5, 3).run(x)
    fast = chain.pipeline.run(x)
    assert fast.dtype == slow.dtype and np.array_equal(fast, slow)


def test_cast_is_dropped_only_before_a_stage_that_rounds_first():
    element = _ward_chain().xforms[1].chain.elements[0]
    stage = ElementStage(element, {}, "x", 0)
    assert optimise([CastStage(5), stage]) == [stage]
    route = StepStage(pcs.RouteMcs(np.array([1, 0, -1]), np.array([0.0, 0.0, 0.3])), 2, 3, "r")
    kept = optimise([CastStage(2), route])
    assert len(kept) == 2 and isinstance(kept[0], CastStage)   # a route copies float64 as is


def test_composed_routes_equal_the_two_routes():
    rng = np.random.default_rng(1)
    a = pcs.RouteMcs(np.array([2, -1, 0, 1]), np.array([0.0, 0.25, 0.0, 0.0]))
    b = pcs.RouteMcs(np.array([1, 3, -1, 0, 1]), np.array([0.0, 0.0, 0.7, 0.0, 0.0]))
    stages = [StepStage(a, 3, 4, "a"), StepStage(b, 4, 5, "b")]
    joined = optimise(stages)
    assert len(joined) == 1
    X = rng.uniform(size=(3, 50))
    want = b.apply(a.apply(X.T))
    assert np.array_equal(joined[0].run(X).T, want)


def test_describe_names_every_stage():
    lines = _ward_chain().pipeline.describe()
    assert lines and all("->" in line for line in lines)
    assert any("mvis-ward.xml M2B0 element 0" in line for line in lines)


def _write(path, x, width):
    tifffile.imwrite(path, x.reshape(-1, width, x.shape[1]), photometric="minisblack",
                     planarconfig="contig")


@pytest.mark.parametrize("threads,block_rows", [(1, None), (2, 3), (3, 1), (4, 7)])
def test_threads_and_chunks_give_the_same_bytes(tmp_path, threads, block_rows):
    width = 37
    x = _ward_inputs(width * 29, seed=3)
    src = tmp_path / "in.tif"
    _write(src, x, width)
    profiles = [(GOLDEN / "mid-ward.xml", {}), (GOLDEN / "mvis-ward.xml", {"tI": 30, "tR": 10})]
    ref = tmp_path / "ref.tif"
    apply_profiles(profiles, src, ref, threads=1, block_rows=1000)
    out = tmp_path / "out.tif"
    apply_profiles(profiles, src, out, threads=threads, block_rows=block_rows)
    assert out.read_bytes() == ref.read_bytes()
    want = _ward_chain().run(x)
    assert np.array_equal(tifffile.imread(out).reshape(-1, 3), want.astype(np.float32))


def test_tiled_input_and_integer_output_through_threads(tmp_path):
    width = 40
    x = _ward_inputs(width * 48, seed=4)
    src = tmp_path / "tiled.tif"
    tifffile.imwrite(src, x.reshape(-1, width, 5), tile=(16, 16), photometric="minisblack",
                     planarconfig="contig")
    profiles = [(GOLDEN / "mid-ward.xml", {}), (GOLDEN / "mvis-ward.xml", {"tI": 30, "tR": 10})]
    outs = []
    for threads in (1, 2):
        out = tmp_path / f"o{threads}.tif"
        apply_profiles(profiles, src, out, threads=threads, encoding="16", block_rows=5)
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]
    want = _ward_chain().run(x)
    got = tifffile.imread(tmp_path / "o2.tif").reshape(-1, 3)
    assert np.array_equal(got, np.clip(np.rint(want.astype(np.float64) * 65535), 0, 65535))


@pytest.mark.parametrize("value", ["0", "-2", "two"])
def test_threads_option_is_checked(tmp_path, value):
    res = CliRunner().invoke(main, ["apply", str(GOLDEN / "mid-ward.xml"), "in.tif", "out.tif",
                                    "--threads", value, "--quiet"])
    assert res.exit_code == 2 and "--threads" in res.output


def test_read_write_floor_unchanged_by_handover(tmp_path):
    """A handed-over block is written as the same bytes as a copied one."""
    a = np.random.default_rng(2).uniform(size=(30, 11, 4)).astype(np.float32)
    for handover, name in ((False, "a.tif"), (True, "b.tif")):
        with tiff.TiffWriter(tmp_path / name, 11, 30, 4, "float32", rows_per_strip=7) as w:
            for y in range(0, 30, 8):
                w.write(a[y:y + 8].copy(), handover=handover)
    assert (tmp_path / "a.tif").read_bytes() == (tmp_path / "b.tif").read_bytes()
    assert np.array_equal(tifffile.imread(tmp_path / "b.tif"), a)


def test_spectral_matrix_chain_equals_its_element():
    """The spectral kind's B2A3 (a matrix) against numpy on the element's own matrix."""
    path = GOLDEN / "spectral-pca-d65-10deg.xml"
    chain = Chain([Link(path)], first_input=False)
    element = chain.xforms[0].chain.elements[0]
    xyz = np.random.default_rng(8).uniform(0.05, 0.9, (500, 3))
    got = chain.run(xyz)
    internal = pcs.xyz_to_internal(xyz)
    X = pcs.xyz_from_internal(internal).astype(np.float32)
    want = element.apply(X)
    assert np.array_equal(got, want)


def test_soft_proof_render_on_threads_writes_the_same_bytes(tmp_path):
    """render_appearance runs blocks on threads through the same ordered runner: the XYZ
    TIFF and the PNG are the bytes of the one-thread run, and match the direct model."""
    from appear_cli import softproof as sp
    from appear_cli.brdf import get_model
    from tests.test_softproof_pipeline import WHITE, _fit_dict, _relief_appearance

    x = np.arange(24)
    h = 0.4 * np.sin(x[None, :] / 3.0) * np.cos(x[:18, None] / 2.0) + 0.3 * x[None, :]
    app = _relief_appearance(tmp_path, h)
    prof = sp.ProfileRenderer.emit(_fit_dict(), tmp_path / "profiles")
    outs = []
    for threads in (1, 3):
        xyz, png = tmp_path / f"x{threads}.tif", tmp_path / f"x{threads}.png"
        sp.render_appearance(app, (40.0, 180.0), (10.0, 0.0), prof, xyz_out=xyz, png_out=png,
                             rows=2, threads=threads)
        outs.append((xyz.read_bytes(), png.read_bytes()))
    assert outs[0] == outs[1]
    sp.render_appearance(app, (40.0, 180.0), (10.0, 0.0), sp.ModelRenderer(get_model("ward"), WHITE),
                         xyz_out=tmp_path / "m.tif", rows=5, threads=1)
    p, m = tifffile.imread(tmp_path / "x3.tif").astype(float), tifffile.imread(tmp_path / "m.tif")
    assert np.all(np.abs(p - m) <= 1e-5 * np.maximum(1.0, np.abs(m)))


@pytest.mark.parametrize("threads", [1, 2])
def test_a_failing_chunk_leaves_no_output(tmp_path, monkeypatch, threads):
    """An error in a worker reaches the caller; the output never appears, no temporary
    file stays behind, and an existing output is not touched."""
    from appear_cli.errors import AppearError

    width = 16
    src = tmp_path / "in.tif"
    _write(src, _ward_inputs(width * 40), width)
    out = tmp_path / "out.tif"
    out.write_bytes(b"old")
    calls = {"n": 0}
    real = Chain.run

    def failing(self, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 3:
            raise AppearError("chunk failed")
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Chain, "run", failing)
    profiles = [(GOLDEN / "mid-ward.xml", {}), (GOLDEN / "mvis-ward.xml", {"tI": 30, "tR": 10})]
    with pytest.raises(AppearError, match="chunk failed"):
        apply_profiles(profiles, src, out, threads=threads, block_rows=4)
    assert out.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.tif", "out.tif"]
