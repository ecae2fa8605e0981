"""Article V: BRDF parameters for any 45:0 XYZ by interpolating the primaries' fits.

The seed's algorithm ("Interpolation Method", Article V), step by step as implemented (the
reading of each step is recorded in ``docs/brdf.md``):

1. Inputs: the input tristimulus value ``I`` (45:0 geometry, Y = 100 scale), the primaries'
   45:0 tristimulus values ``I_i`` and their fitted BRDF parameters ``B_i`` (i = 1..8).
2. Chromaticity coordinates ``C = (x, y, z)`` of ``I`` and ``C_i`` of ``I_i``
   (``x = X/(X+Y+Z)`` ...); distances ``d_i = ||C - C_i||_p`` (p = 2, Euclidean).
3. ``S`` = the indices of the primaries sorted by ascending ``d_i`` (ties: the primaries' order).
4. ``E = 1000`` once, then for ``n = 1 .. 8`` (the seed's steps b to f; the reset of E in step a
   is read as happening once, before the loop, otherwise the loop would always end at n = 8):

   * ``D_i = ||I - I_{S_i}||`` (Euclidean in XYZ) for ``i = 1..n``;
   * ``T' = sum I_{S_i} D_i^-mu / sum D_i^-mu`` (mu = 1);
   * ``E' = Delta E00(T', I)`` (CIELAB relative to the fit's diffuse white);
   * if ``E' < E``: ``E = E'``, ``T = T'``, ``B = sum B_{S_i} D_i^-mu / sum D_i^-mu``.

5. Diffuse scaling: ``a = I_x / T_x``, ``b = I_y / T_y``, ``c = I_z / T_z``; the diffuse
   parameters of ``B`` become ``(a Rd_X, b Rd_Y, c Rd_Z)``; the specular ones stay as
   interpolated.

Edge cases (not in the seed): a zero distance ``D_i`` (the input equals a primary) takes the
limit of inverse-distance weighting, i.e. that primary alone (distances are floored at 1e-12);
a black input (``X+Y+Z = 0``) takes the white's chromaticity; a zero ``T_c`` leaves that scale at 1.

Vectorised: all inputs at once, the growing groups as cumulative sums over the sorted primaries.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from appear_cli.defaults import PCS_WHITE
from appear_cli.errors import AppearError
from appear_cli.parallel import for_each_block

#: Neugebauer primary names in the seed's order (Article V weights).
PRIMARY_NAMES = ("W", "C", "M", "Y", "B", "G", "R", "K")

#: Colours per block (independent blocks on threads; 8192 keeps their (n, 8, 3) temporaries in
#: the cache: 262,144 colours 4.4 s at 65,536 on 1 thread, 1.43 s at 8192 on 2, load ~1).
_BLOCK = 8192


class Interpolator:
    """The Article V interpolation over fitted primaries (a ``fit-brdf`` output).

    Parameters
    ----------
    model : str or BRDFModel
        The BRDF model of the fits.
    names : sequence of str
        The primaries' names.
    xyz_primaries : array_like, shape (K, 3)
        Their 45:0 XYZ ``I_i``, Y = 100.
    params : array_like, shape (K, P)
        Their fitted parameters ``B_i``.
    white : array_like, shape (3,)
        The diffuse white (Y = 100), the CIELAB reference of step 4.
    mu : float, optional
        The inverse-distance exponent (1 in the seed).
    p : float, optional
        The norm of the chromaticity distances (2: Euclidean).

    Raises
    ------
    AppearError
        Malformed XYZ or a wrong number of parameters.
    """

    def __init__(self, model, names, xyz_primaries, params, white, mu: float = 1.0, p: float = 2.0):
        from appear_cli.brdf.models import get_model

        self.model = get_model(model) if isinstance(model, str) else model
        self.names = list(names)
        self.xyz = np.asarray(xyz_primaries, dtype=float)          # (K, 3), Y = 100
        self.params = np.asarray(params, dtype=float)              # (K, P)
        self.white = np.asarray(white, dtype=float)                # (3,), Y = 100 (Lab reference)
        self.mu = float(mu)
        self.p = float(p)
        if self.xyz.ndim != 2 or self.xyz.shape[1] != 3 or len(self.xyz) < 1:
            raise AppearError("the primaries need 45:0 XYZ values (K x 3)")
        if self.params.shape != (len(self.xyz), self.model.n_parameters):
            raise AppearError(f"the primaries need {self.model.n_parameters} parameters each")
        self._chroma = _chromaticity(self.xyz, self.white)

    @classmethod
    def from_fit(cls, fit: dict, where=None, xyz_source: str = "model", mu: float = 1.0,
                 p: float = 2.0) -> "Interpolator":
        """The interpolator of a ``fit-brdf`` output dict.

        Parameters
        ----------
        fit : dict
            The fit (``model``, ``samples`` with ``xyz_045`` and ``values``, optional ``white`` on
            the Y = 1 scale).
        where : str, optional
            The file, for messages.
        xyz_source : str, optional
            ``"model"`` (the fitted ``xyz_045``) or ``"measured"`` (``xyz_045_measured``).
        mu : float, optional
            The inverse-distance exponent.
        p : float, optional
            The norm of the chromaticity distances.

        Returns
        -------
        Interpolator
            Over the primaries W, C, M, Y, B, G, R, K first, then any other samples.

        Raises
        ------
        AppearError
            Not a fit, an unknown model, fewer than two samples, or malformed values.
        """
        from appear_cli.brdf.models import get_model

        if not isinstance(fit, dict) or "model" not in fit or not isinstance(fit.get("samples"), dict):
            raise AppearError("not a BRDF fit file (needs 'model' and 'samples')", where=where)
        try:
            model = get_model(fit["model"])
        except AppearError as e:  # name the file the model name came from
            raise AppearError(e.message, where=where) from None
        samples = fit["samples"]
        names = [n for n in PRIMARY_NAMES if n in samples] + sorted(n for n in samples if n not in PRIMARY_NAMES)
        if len(names) < 2:
            raise AppearError("the primaries file needs at least two samples", where=where)
        key = {"model": "xyz_045", "measured": "xyz_045_measured"}.get(xyz_source)
        if key is None:
            raise AppearError(f"xyz source must be 'model' or 'measured', not {xyz_source!r}")
        xyz, par = [], []
        for n in names:
            s = samples[n]
            if not isinstance(s, dict) or key not in s or "values" not in s:
                raise AppearError(f"sample {n!r} lacks {key!r} or 'values'", where=where)
            xyz.append(s[key])
            par.append(s["values"])
        try:
            xyz = np.array(xyz, dtype=float)
            par = np.array(par, dtype=float)
        except ValueError:
            raise AppearError("primaries' values are not numeric arrays of equal length", where=where)
        if not (np.isfinite(xyz).all() and np.isfinite(par).all()):
            raise AppearError("primaries' values must be finite numbers", where=where)
        white = 100.0 * np.asarray(fit.get("white", PCS_WHITE), dtype=float)
        return cls(model, names, xyz, par, white, mu, p)

    def interpolate(self, xyz) -> np.ndarray:
        """Parameters for input XYZ (Y = 100 scale, 45:0).

        Parameters
        ----------
        xyz : array_like, shape (N, 3)
            Input tristimulus values ``I``.

        Returns
        -------
        ndarray, shape (N, P)
            BRDF parameters after the diffuse scaling of step 5.
        """
        return self.interpolate_details(xyz)[0]

    def interpolate_details(self, xyz):
        """The interpolation with its intermediate values, in blocks.

        Parameters
        ----------
        xyz : array_like, shape (N, 3)
            Input tristimulus values ``I``, Y = 100.

        Returns
        -------
        params : ndarray, shape (N, P)
            BRDF parameters.
        T : ndarray, shape (N, 3)
            The weighted mean of the chosen primaries' XYZ (step 4).
        n_used : ndarray of int, shape (N,)
            How many primaries were mixed.
        de00 : ndarray, shape (N,)
            Delta E00 between ``T`` and ``I``.

        Raises
        ------
        AppearError
            Input not N x 3.
        """
        X = np.asarray(xyz, dtype=float)
        if X.ndim != 2 or X.shape[1] != 3:
            raise AppearError(f"interpolation input must be N x 3 XYZ, got shape {X.shape}")
        N = len(X)
        P = self.model.n_parameters
        out = np.empty((N, P))
        T = np.empty((N, 3))
        n_used = np.empty(N, dtype=int)
        de = np.empty(N)
        def run(a: int, b: int) -> None:
            out[a:b], T[a:b], n_used[a:b], de[a:b] = self._block(X[a:b])

        for_each_block(run, N, _BLOCK)  # rows are independent: the same values on any threads
        return out, T, n_used, de

    def _block(self, I):
        from appear_cli.colorimetry import delta_e, xyz_to_lab

        C = _chromaticity(I, self.white)                                        # (n, 3)
        d = np.linalg.norm(C[:, None, :] - self._chroma[None, :, :], ord=None, axis=-1) \
            if self.p == 2 else (np.abs(C[:, None, :] - self._chroma[None]) ** self.p).sum(-1) ** (1 / self.p)
        S = np.argsort(d, axis=1, kind="stable")                                 # step 3
        Is = self.xyz[S]                                                         # (n, K, 3)
        Bs = self.params[S]                                                      # (n, K, P)
        D = np.maximum(np.linalg.norm(I[:, None, :] - Is, axis=-1), 1e-12)      # (n, K)
        w = D ** (-self.mu)
        cw = np.cumsum(w, axis=1)                                                # groups n = 1..K
        Tn = np.cumsum(Is * w[..., None], axis=1) / cw[..., None]                # (n, K, 3)
        # CIELAB of the input once (not once per group: the conversion is per pixel, the same values)
        lab_I = np.broadcast_to(xyz_to_lab(I, self.white)[:, None, :], Tn.shape)
        En = delta_e(xyz_to_lab(Tn, self.white), lab_I, "de00")
        En = np.where(np.isfinite(En), En, np.inf)
        # strict improvement from E = 1000: the first group reaching the minimum wins
        best = np.argmin(np.where(En < 1000.0, En, np.inf), axis=1)
        rows = np.arange(len(I))
        T = Tn[rows, best]
        B = (np.cumsum(Bs * w[..., None], axis=1) / cw[..., None])[rows, best].copy()
        with np.errstate(divide="ignore", invalid="ignore"):
            scale = np.where(np.abs(T) > 0, I / np.where(np.abs(T) > 0, T, 1.0), 1.0)    # step 5
        idx = list(self.model.diffuse)
        B[:, idx] = B[:, idx] * scale
        return B, T, best + 1, En[rows, best]


def _chromaticity(xyz, white):
    s = xyz.sum(-1, keepdims=True)
    wc = white / white.sum()
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(s > 0, xyz / np.where(s > 0, s, 1.0), wc)


def interpolator(fit: dict, **kw):
    """``f(xyz (N, 3), Y = 100) -> params (N, P)`` for a fit dict (used by profile emission).

    Parameters
    ----------
    fit : dict
        A ``fit-brdf`` output.
    **kw
        Keywords of :meth:`Interpolator.from_fit`.

    Returns
    -------
    callable
        :meth:`Interpolator.interpolate` of the fit.
    """
    return Interpolator.from_fit(fit, **kw).interpolate


def interpolate_parameters(fit: dict, xyz, **kw) -> np.ndarray:
    """Article V parameters for XYZ from a fit dict of the primaries.

    Parameters
    ----------
    fit : dict
        A ``fit-brdf`` output.
    xyz : array_like, shape (N, 3)
        45:0 XYZ, Y = 100.
    **kw
        Keywords of :meth:`Interpolator.from_fit`.

    Returns
    -------
    ndarray, shape (N, P)
        BRDF parameters.
    """
    return Interpolator.from_fit(fit, **kw).interpolate(xyz)


def load_fit(path) -> dict:
    """A ``fit-brdf`` output file as a dict (errors name the file).

    Parameters
    ----------
    path : str or path_like
        The JSON file.

    Returns
    -------
    dict
        Its contents (:func:`appear_cli.fileio.read_json`).
    """
    from appear_cli.fileio import read_json

    return read_json(path, "JSON fit file")


# --- files --------------------------------------------------------------------------------

def text_line_of(path, offset: int) -> int:
    """1-based line number of byte ``offset`` in the file at ``path``.

    Parameters
    ----------
    path : str or path_like
        The file.
    offset : int
        A byte offset.

    Returns
    -------
    int
        The line number.
    """
    with open(path, "rb") as fh:
        return fh.read(offset).count(b"\n") + 1


def read_xyz_table(path):
    """Sample ids and XYZ of a CSV with columns ``X, Y, Z`` (optional ``sample``/``id``).

    Parameters
    ----------
    path : str or path_like
        The CSV (``#`` comment lines and blank lines skipped).

    Returns
    -------
    ids : list of str
        Sample ids (1-based row numbers without an id column).
    xyz : ndarray, shape (N, 3)
        The values as written.

    Raises
    ------
    AppearError
        Not UTF-8, no X, Y, Z columns, a bad or negative number (``file:line``), or no rows.
    """
    import csv

    p = Path(path)
    rows = []
    try:
        with open(p, encoding="utf-8", newline="") as fh:
            text = fh.read()
    except UnicodeDecodeError as e:
        line = text_line_of(p, e.start)
        raise AppearError("not UTF-8 text (expected a CSV table with columns X, Y, Z)",
                          where=f"{p}:{line}") from None
    lines = [(k, ln) for k, ln in enumerate(text.splitlines(), 1) if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise AppearError("empty table", where=str(p))
    reader = list(csv.reader([ln for _, ln in lines]))
    header = [h.strip().lower() for h in reader[0]]
    try:
        cx, cy, cz = (header.index(c) for c in ("x", "y", "z"))
    except ValueError:
        raise AppearError(f"needs columns X, Y, Z (has {', '.join(reader[0])})", where=f"{p}:{lines[0][0]}")
    cid = next((header.index(c) for c in ("sample", "sample_id", "id", "name") if c in header), None)
    ids = []
    for (lineno, _), cells in zip(lines[1:], reader[1:]):
        try:
            v = [float(cells[c]) for c in (cx, cy, cz)]
        except (ValueError, IndexError):
            raise AppearError("X, Y, Z must be numbers", where=f"{p}:{lineno}")
        if not all(np.isfinite(v)) or min(v) < 0:
            raise AppearError("X, Y, Z must be finite and non-negative", where=f"{p}:{lineno}")
        rows.append(v)
        ids.append(cells[cid].strip() if cid is not None and cid < len(cells) else str(len(ids) + 1))
    if not rows:
        raise AppearError("no data rows", where=str(p))
    return ids, np.array(rows)


def interpolate_file(primaries, input_path, output_path, xyz_scale: float | None = None,
                     xyz_source: str = "model", rows: int = 256, quiet: bool = True) -> dict:
    """``appear interpolate-brdf``: XYZ table (CSV) or 3-channel TIFF in, parameters out.

    Parameters
    ----------
    primaries : dict or str or path_like
        The ``fit-brdf`` output of the primaries (or its file).
    input_path : str or path_like
        A CSV of XYZ (:func:`read_xyz_table`) or a 3-channel XYZ TIFF.
    output_path : str or path_like
        CSV out: the columns of :func:`write_parameter_table`. TIFF out: float32 with one sample
        per parameter and JSON metadata (model, channels, white), streamed block by block.
    xyz_scale : float, optional
        The Y of the perfect diffuser in the input: default 100 for CSV (Y = 100 scale), 1 for
        TIFF (float samples on the Y = 1 scale; 8/16-bit samples are read with
        ``to_unit_float``, so full scale is Y = 1).
    xyz_source : str, optional
        ``"model"`` (the fitted ``xyz_045``) or ``"measured"`` (``xyz_045_measured``).
    rows : int, optional
        TIFF rows per block.
    quiet : bool, optional
        No progress on stderr.

    Returns
    -------
    dict
        ``pixels`` and ``model`` (TIFF) or ``rows``, ``model`` and ``mean_n_primaries`` (CSV).

    Raises
    ------
    AppearError
        A missing or unsupported input, not 3 channels, non-finite samples, a bad fit.
    """
    from appear_cli.progress import Progress

    fit = primaries if isinstance(primaries, dict) else load_fit(primaries)
    where = None if isinstance(primaries, dict) else str(primaries)
    itp = Interpolator.from_fit(fit, where=where, xyz_source=xyz_source)
    inp = Path(input_path)
    if not inp.is_file():
        raise AppearError("input file not found", where=str(inp))
    inputs = (inp,) if isinstance(primaries, dict) else (inp, Path(primaries))
    from appear_cli.io.tiff import refuse_other_image

    refuse_other_image(inp)
    if inp.suffix.lower() in (".tif", ".tiff"):
        from appear_cli.io.tiff import TiffWriter, open_tiff, require_finite, to_unit_float

        with open_tiff(inp) as r:
            if r.channels != 3:
                raise AppearError(f"needs a 3-channel XYZ image, this one has {r.channels}", where=str(inp))
            meta = {"format": "appear-brdf-parameters", "version": 1, "model": itp.model.name,
                    "channels": list(itp.model.parameters), "white": [float(v) for v in itp.white / 100],
                    "source": inp.name}
            with Progress("interpolating", total=r.height, quiet=quiet) as prog, \
                    TiffWriter(output_path, r.width, r.height, itp.model.n_parameters, np.float32,
                               metadata=meta, inputs=inputs) as w:
                for y0, block in r.blocks(rows=rows):
                    require_finite(block, y0, inp)
                    x = to_unit_float(block).astype(float).reshape(-1, 3) * (100.0 / (xyz_scale or 1.0))
                    par = itp.interpolate(x).reshape(block.shape[0], block.shape[1], -1)
                    w.write(par.astype(np.float32))
                    prog.advance(block.shape[0])
        return {"pixels": r.width * r.height, "model": itp.model.name}
    ids, xyz = read_xyz_table(inp)
    xyz = xyz * (100.0 / (xyz_scale or 100.0))
    n_used = write_parameter_table(output_path, itp, ids, xyz, inputs)
    return {"rows": len(ids), "model": itp.model.name, "mean_n_primaries": float(n_used.mean())}


def write_parameter_table(path, itp: "Interpolator", ids, xyz, inputs=()) -> np.ndarray:
    """Interpolate ``xyz`` and write one CSV row per input.

    Parameters
    ----------
    path : str or path_like
        The CSV written.
    itp : Interpolator
        The interpolation.
    ids : sequence of str
        Sample ids.
    xyz : array_like, shape (N, 3)
        45:0 XYZ, Y = 100.
    inputs : tuple of path_like, optional
        Input files the output must not overwrite.

    Returns
    -------
    ndarray of int, shape (N,)
        The number of primaries mixed per row.

    Notes
    -----
    Columns: ``sample``, the model's parameters, ``I_X, I_Y, I_Z`` (the XYZ interpolated: the
    input, slope-adjusted on the AIB path), ``T_X, T_Y, T_Z`` (the weighted mean of the chosen
    primaries' XYZ, step 4 of Article V, before the diffuse scaling of step 5), ``n_primaries``
    and ``dE00_T`` (Delta E00 between T and I). The scaling makes the parameters reproduce I,
    so ``dE00_T`` measures how far the input is from the primaries' mixtures, not an error of
    the result. ``appear interpolate-brdf --help`` says the same to users.
    """
    from appear_cli.fileio import write_text

    par, T, n_used, de = itp.interpolate_details(xyz)
    head = (["sample"] + list(itp.model.parameters)
            + ["I_X", "I_Y", "I_Z", "T_X", "T_Y", "T_Z", "n_primaries", "dE00_T"])
    lines = [",".join(head)]
    for k, name in enumerate(ids):
        vals = ([f"{v:.8g}" for v in par[k]] + [f"{v:.8g}" for v in xyz[k]] + [f"{v:.8g}" for v in T[k]]
                + [str(int(n_used[k])), f"{de[k]:.6g}"])
        lines.append(",".join([name] + vals))
    write_text(path, "\n".join(lines) + "\n", inputs=inputs)
    return n_used


def evaluate_on_gonio(fit: dict, table, samples=None, xyz_source: str = "model", where=None) -> dict:
    """Article V's evaluation of the interpolation on measured gonio data.

    Interpolate each sample's measured 45:0 XYZ, render the model with the interpolated
    parameters at all the sample's geometries and compare with the measurements (dE00 per
    region, CIELAB relative to the table's diffuse white).

    Parameters
    ----------
    fit : dict
        The ``fit-brdf`` output of the primaries.
    table : GonioTable
        Gonio measurements with a 45:0 measurement per sample.
    samples : sequence of str, optional
        Samples to evaluate (default: every one that is not a primary of the fit).
    xyz_source : str, optional
        ``"model"`` (the fitted ``xyz_045``) or ``"measured"`` (``xyz_045_measured``).
    where : str, optional
        The fit's file, for messages.

    Returns
    -------
    dict
        ``format="appear-brdf-interpolation-check"``: per sample the parameters, primaries
        mixed, ``dE00_T`` and dE00 per region, and a summary.

    Raises
    ------
    AppearError
        No samples, or a sample without 45:0 measurement.
    """
    from appear_cli.brdf.fit import region_stats

    itp = Interpolator.from_fit(fit, where=where, xyz_source=xyz_source)
    names = [s for s in table.samples if s not in itp.names] if samples is None else list(samples)
    if not names:
        raise AppearError("no samples to evaluate (all are primaries of the fit)", where=table.source)
    regions = table.regions()
    W = np.asarray(fit.get("white", table.white / 100.0), dtype=float)
    from appear_cli.colorimetry import delta_e_xyz

    out, all_de, all_reg = {}, [], []
    for s in names:
        rows = table.rows_of(s)
        m45 = rows[(np.abs(table.theta_i[rows] - 45.0) < 1e-6) & (np.abs(table.theta_r[rows]) < 1e-6)
                   & table.inplane[rows]]
        if len(m45) == 0:
            raise AppearError(f"sample {s!r} has no 45:0 measurement (theta_i 45, theta_r 0)", where=table.source)
        params, T, n_used, de_t = itp.interpolate_details(table.xyz[m45[:1]])
        pred = 100.0 * itp.model.evaluate(params[0], table.L[rows], table.V[rows], None, W)
        de = delta_e_xyz(pred, table.xyz[rows], table.white, "de00")
        out[s] = {"values": [float(v) for v in params[0]], "n_primaries": int(n_used[0]),
                  "dE00_T": float(de_t[0]), "de00": region_stats(de, regions[rows])}
        all_de.append(de)
        all_reg.append(regions[rows])
    return {"format": "appear-brdf-interpolation-check", "version": 1, "model": itp.model.name,
            "parameters": list(itp.model.parameters), "primaries": itp.names, "xyz_source": xyz_source,
            "summary": {"de00": region_stats(np.concatenate(all_de), np.concatenate(all_reg))},
            "samples": out}
