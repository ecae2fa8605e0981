"""``appear apply PROFILES... --batch 'in/*.tif' --out-dir out/``: one chain over many TIFFs.

Every input is checked (a TIFF the chain takes, an output name not taken twice, no output
onto an input) before the first output is written; then each image runs locally (the chain
built once) or, with a scheduler, on the Dask cluster (one cluster, the chain shipped once:
:class:`~appear_cli.iccmax.cmm.distributed.ClusterApply`), one output per input under the
input's file name, and one summary line each. This module imports Dask only when a
scheduler is given.
"""

from __future__ import annotations

import glob
import time
from pathlib import Path

from appear_cli.errors import AppearError

#: Most images one ``--batch`` pattern may name.
MAX_BATCH = 100_000


def batch_inputs(pattern: str) -> list[Path]:
    """The TIFF files ``pattern`` matches (``glob`` syntax, ``**`` recursive), sorted.

    Parameters
    ----------
    pattern : str
        A glob pattern (``in/*.tif``, ``in/**/*.tiff``).

    Returns
    -------
    list of pathlib.Path
        The matching files, sorted by name.

    Raises
    ------
    AppearError
        No match, a match that is not a TIFF, more than :data:`MAX_BATCH` files.
    """
    from appear_cli.iccmax.cmm.formats import is_tiff

    names = sorted(glob.glob(str(pattern), recursive=True))
    files = [Path(n) for n in names if Path(n).is_file()]
    if not files:
        raise AppearError(f"--batch {pattern!r} matches no file")
    others = [str(f) for f in files if not is_tiff(f)]
    if others:
        raise AppearError(f"--batch runs over TIFF images (.tif, .tiff); {pattern!r} also "
                          f"matches {len(others)} other file(s)", where=others[0])
    if len(files) > MAX_BATCH:
        raise AppearError(f"--batch {pattern!r} matches {len(files)} files, more than "
                          f"{MAX_BATCH}")
    return files


def batch_outputs(inputs: list[Path], out_dir) -> list[Path]:
    """The output of each input: ``out_dir / input name``.

    Parameters
    ----------
    inputs : list of pathlib.Path
        The batch's images (:func:`batch_inputs`).
    out_dir
        The output folder (it may not exist yet; its parent must).

    Returns
    -------
    list of pathlib.Path
        One output per input, in order.

    Raises
    ------
    AppearError
        Two inputs of one name, an output onto an input, an ``out_dir`` that is a file.
    """
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise AppearError("--out-dir is not a folder", where=str(out_dir))
    if not out_dir.parent.is_dir():
        raise AppearError("--out-dir: its parent folder does not exist", where=str(out_dir))
    outputs, seen = [], {}
    resolved_inputs = {p.resolve() for p in inputs}
    for p in inputs:
        out = out_dir / p.name
        if p.name in seen:
            raise AppearError(f"two inputs named {p.name} ({seen[p.name]} and {p}) would write "
                              f"the same output in {out_dir}", where=str(p))
        seen[p.name] = p
        if out.resolve() in resolved_inputs:
            raise AppearError(f"the output {out} would overwrite an input; choose another "
                              "--out-dir", where=str(out_dir))
        outputs.append(out)
    return outputs


def _check_inputs(inputs: list[Path], n_in: int) -> None:
    from appear_cli.io.tiff import open_tiff

    for p in inputs:
        with open_tiff(p) as r:
            if r.channels != n_in:
                raise AppearError(f"the image has {r.channels} channels, the chain takes {n_in}",
                                  where=str(p))


def apply_batch(profiles, pattern: str, out_dir, *, scheduler: str | None = None,
                intent: int | None = None, direction: str | None = None,
                encoding: str | None = None, quiet: bool = True, echo=None,
                tile: int | None = None, compress: bool = False, planar: bool = False,
                task_size: int | None = None) -> list[dict]:
    """Run one chain over every TIFF ``pattern`` matches, into ``out_dir`` under their names.

    Locally (the profiles parsed once for the batch), or on the Dask cluster
    ``scheduler``. An error stops the batch; the outputs written before stay (each is
    complete), the failing one leaves nothing.

    Parameters
    ----------
    profiles
        As :func:`~appear_cli.iccmax.cmm.apply.apply_profiles` takes them.
    pattern : str
        The images (:func:`batch_inputs`).
    out_dir
        The output folder, created when absent (:func:`batch_outputs`).
    scheduler : str or None
        A Dask scheduler's address or ``local`` / ``local:N``
        (:func:`~appear_cli.iccmax.cmm.distributed.connect`); None: this process.
    intent, direction, encoding, quiet
        As :func:`~appear_cli.iccmax.cmm.apply.apply_profiles`.
    echo : callable or None
        Receives one summary line per image as it is written.
    tile, compress, planar
        The output TIFFs' layout, as :func:`~appear_cli.iccmax.cmm.apply.apply_tiff`.
    task_size : int or None
        With a scheduler: tiles of that many pixels a side per task.

    Returns
    -------
    list of dict
        The summaries of :func:`~appear_cli.iccmax.cmm.apply.apply_profiles` plus
        ``input``, ``output``, ``seconds``.
    """
    inputs = batch_inputs(pattern)
    outputs = batch_outputs(inputs, out_dir)
    options = dict(tile=tile, compress=compress, planar=planar)
    results = []

    def done(summary, inp, out, t0):
        summary.update(input=str(inp), output=str(out), seconds=time.perf_counter() - t0)
        results.append(summary)
        if echo is not None:
            echo(f"{out}: {summary['pixels']} pixels, {summary['src'].strip() or '?'} -> "
                 f"{summary['dst'].strip() or '?'}, {summary['seconds']:.1f} s"
                 + (f", {summary['tasks']} tasks" if "tasks" in summary else ""))

    if scheduler is None:
        from appear_cli.iccmax.cmm.apply import apply_profiles, as_links
        from appear_cli.iccmax.cmm.chain import Chain, Link
        from appear_cli.iccmax.profile import load_profile

        links = [Link(l.profile if hasattr(l.profile, "header") else load_profile(l.profile),
                      l.intent, l.env, l.pcc)
                 for l in as_links(profiles, intent)]   # profiles parsed once for the batch
        first = True if direction is None else direction == "forward"
        _check_inputs(inputs, Chain(links, first_input=first).n_in)
        Path(out_dir).mkdir(exist_ok=True)
        for inp, out in zip(inputs, outputs):
            t0 = time.perf_counter()
            done(apply_profiles(links, inp, out, direction=direction, encoding=encoding,
                                quiet=quiet, **options), inp, out, t0)
        return results
    from appear_cli.iccmax.cmm.distributed import ClusterApply, connect

    with connect(scheduler, quiet) as client:
        run = ClusterApply(client, profiles, intent, direction, encoding)
        _check_inputs(inputs, run.chain.n_in)
        Path(out_dir).mkdir(exist_ok=True)
        for inp, out in zip(inputs, outputs):
            t0 = time.perf_counter()
            done(run.image(inp, out, quiet=quiet, task_size=task_size, **options), inp, out, t0)
    return results
