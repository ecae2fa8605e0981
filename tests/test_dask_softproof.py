"""``appear softproof --scheduler``: the rendering on a real local Dask cluster (127.0.0.1)
gives the same files (sRGB previews, XYZ TIFFs, contact sheet) byte for byte and the same
summary as the local run, for the profiles engine over a light sweep and the model engine."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

pytest.importorskip("distributed")

from appear_cli.cli import main  # noqa: E402
from tests.softproof_inputs import write_proof_inputs  # noqa: E402


@pytest.fixture(scope="module")
def relief(tmp_path_factory):
    d = tmp_path_factory.mktemp("dask-sp")
    yy, xx = np.mgrid[0:90, 0:75]
    write_proof_inputs(d, 3 * np.sin(xx / 7.0) * np.cos(yy / 11.0), seed=7)
    return d


def _proof(relief, out, *extra):
    out.mkdir()
    args = ["softproof", "--color", relief / "c.tif", "--height", relief / "h.tif", "--pitch", "0.1mm",
            "--height-unit", "0.05mm", "--primaries", relief / "prim.json", "--slopes",
            relief / "slopes.json", "-o", out / "p.png", "--json", out / "s.json", "--rows", "16", *extra]
    r = CliRunner().invoke(main, [str(a) for a in args])
    assert r.exit_code == 0, r.output
    summary = json.loads((out / "s.json").read_text())
    summary.pop("profiles", None)   # the emitted profiles' temporary folder
    return json.loads(json.dumps(summary).replace(str(out), "OUT")), r.output


@pytest.mark.parametrize("engine, extra, workers", [
    ("profiles", ["--sweep", "0:30:30", "--xyz-out"], "local:2"),
    ("model", ["--light", "30,90", "--xyz-out"], "local:1"),
])
def test_cluster_render_equals_local(relief, tmp_path, engine, extra, workers):
    extra = extra[:-1] + ["--xyz-out", None]
    names = []

    def run(folder, *more):
        args = [a if a is not None else tmp_path / folder / "x.tif" for a in extra]
        return _proof(relief, tmp_path / folder, "--engine", engine, *args, *more)

    local, _ = run("local", "-q")
    dist, output = run("dask", "--scheduler", workers, "-q")
    assert dist == local
    files = sorted(p.name for p in (tmp_path / "local").iterdir())
    assert files == sorted(p.name for p in (tmp_path / "dask").iterdir())   # no temporary left
    for name in files:
        if name != "s.json":
            names.append(name)
            assert (tmp_path / "dask" / name).read_bytes() == (tmp_path / "local" / name).read_bytes(), name
    if engine == "profiles":
        assert names == ["p_L0.png", "p_L30.png", "p_sheet.png", "x_L0.tif", "x_L30.tif"]
        assert len(local["renders"]) == 2 and local["renders"][0]["y_max"] > local["renders"][0]["y_min"]
    else:
        assert names == ["p.png", "x.tif"]


def test_bad_scheduler_is_refused_before_any_output(relief, tmp_path):
    r = CliRunner().invoke(main, ["softproof", "--color", str(relief / "c.tif"), "--height",
                                  str(relief / "h.tif"), "--pitch", "0.1mm", "--height-unit", "0.05mm",
                                  "--primaries", str(relief / "prim.json"), "-o", str(tmp_path / "p.png"),
                                  "--scheduler", "nowhere", "-q"])
    assert r.exit_code == 2 and "give a Dask scheduler address" in r.output
    assert list(tmp_path.iterdir()) == []
