"""``appear apply --scheduler`` with binary profiles (issue #11): the iccMAX binary goldens
(MID -> MVIS with ``-e`` variables) and an ICC v2 lut16 CMYK profile, on a real
``distributed.LocalCluster`` (the library's ``local:2``: 127.0.0.1 only, closed on exit).
Outputs are compared byte for byte with the local ``apply_profiles`` (the binaries' and the
XML goldens'), and the v2 profile's with its closed form."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import tifffile

pytest.importorskip("distributed")

from appear_cli.iccmax.cmm import apply_profiles  # noqa: E402
from appear_cli.iccmax.cmm.distributed import ClusterApply, connect  # noqa: E402
from appear_cli.io.tiff import open_tiff  # noqa: E402
from tests.test_icc1 import closed_form_lab, cmyk_profile_bytes  # noqa: E402

GOLDEN = Path(__file__).resolve().parent.parent / "fixtures" / "golden"
ENV = {"tI": 30.0, "tR": 10.0}


@pytest.fixture(scope="module")
def client():
    with connect("local:2", timeout=60) as c:
        c.wait_for_workers(2, timeout=60)
        assert c.scheduler.address.startswith("tcp://127.0.0.1:")
        yield c
        cluster = c.cluster
    assert cluster.status.name == "closed"


def _same_pixels(a, b):
    with open_tiff(a) as x, open_tiff(b) as y:
        assert np.array_equal(x.read(), y.read())


def _same_bytes(a, b):
    _same_pixels(a, b)
    assert Path(a).read_bytes() == Path(b).read_bytes()


def test_binary_mid_to_mvis_on_the_cluster_equals_local_and_xml(client, tmp_path):
    rng = np.random.default_rng(4)
    src = tmp_path / "mid.tif"
    tifffile.imwrite(src, rng.uniform(0.05, 0.95, (300, 257, 5)).astype(np.float32),
                     photometric="minisblack", planarconfig="contig", tile=(64, 64))
    binary = [(GOLDEN / "mid-ward.icc", {}), (GOLDEN / "mvis-ward.icc", ENV)]
    xml = [(GOLDEN / "mid-ward.xml", {}), (GOLDEN / "mvis-ward.xml", ENV)]
    local_xml, local_bin, dask_bin = (tmp_path / n for n in ("x.tif", "b.tif", "d.tif"))
    apply_profiles(xml, src, local_xml, quiet=True)
    apply_profiles(binary, src, local_bin, quiet=True)
    summary = ClusterApply(client, binary).image(src, dask_bin, quiet=True, task_size=128)
    assert summary["tasks"] == 9 and summary["workers"] == 2
    _same_bytes(dask_bin, local_bin)
    _same_pixels(dask_bin, local_xml)      # the binary runs as its XML, to the bit (the
    # metadata differ: they name the profiles' files)
    with open_tiff(dask_bin) as r:          # the chain really ran: XYZ, not a copy
        y = r.read()[..., 1]
        assert r.channels == 3 and 0 < y.min() and y.max() < 5 and y.std() > 0


def test_v2_lut16_binary_on_the_cluster_equals_local_and_the_closed_form(client, tmp_path):
    prof = tmp_path / "cmyk-v2.icc"
    prof.write_bytes(cmyk_profile_bytes("lut16Type", "2.40"))
    rng = np.random.default_rng(9)
    image = rng.integers(0, 65536, size=(130, 90, 4), dtype=np.uint16)
    src = tmp_path / "cmyk.tif"
    tifffile.imwrite(src, image, photometric="separated")
    local, dask = tmp_path / "local.tif", tmp_path / "dask.tif"
    apply_profiles([(prof, {})], src, local, quiet=True, encoding="float32")
    summary = ClusterApply(client, [(prof, {})], encoding="float32").image(
        src, dask, quiet=True, task_size=64)
    assert summary["tasks"] == 6
    _same_bytes(dask, local)
    with open_tiff(dask) as r:
        lab = r.read().reshape(-1, 3).astype(np.float64)
    ref = closed_form_lab(image.reshape(-1, 4) / 65535.0, "lut16Type")
    want = np.stack([ref[:, 0] / 100, (ref[:, 1] + 128) / 255, (ref[:, 2] + 128) / 255], 1)
    assert np.abs(lab - want).max() < 2e-5      # float Lab in its unit form


def test_command_line_scheduler_with_a_binary_profile(tmp_path):
    """``appear apply X.icc IN OUT --scheduler local:1`` writes the local run's bytes;
    ``--cmm lcms`` (littleCMS runs in this process only) is refused with the scheduler."""
    from click.testing import CliRunner

    from appear_cli.cli import main

    prof = tmp_path / "cmyk-v2.icc"
    prof.write_bytes(cmyk_profile_bytes("lut16Type", "2.40"))
    src = tmp_path / "in.tif"
    tifffile.imwrite(src, np.random.default_rng(3).random((40, 30, 4)).astype(np.float32),
                     photometric="separated")

    def run(*args):
        return CliRunner().invoke(main, ["apply", str(prof), str(src), *map(str, args), "-q"])

    r = run(tmp_path / "local.tif")
    assert r.exit_code == 0, r.output
    r = run(tmp_path / "dask.tif", "--scheduler", "local:1")
    assert r.exit_code == 0, r.output
    _same_bytes(tmp_path / "dask.tif", tmp_path / "local.tif")
    before = sorted(p.name for p in tmp_path.iterdir())
    r = run(tmp_path / "lcms.tif", "--scheduler", "local:1", "--cmm", "lcms")
    assert r.exit_code == 2 and "--cmm lcms is not available with --scheduler" in r.output
    assert "Traceback" not in r.output and sorted(p.name for p in tmp_path.iterdir()) == before
