"""``appear softproof --scheduler``: the rendering of the appearance image (MID -> MCS -> MVIS
per pixel, the costly step) as tasks on a Dask cluster.

:func:`cluster_render` connects (``tcp://host:port``, ``local``, ``local:N``: see
:func:`appear_cli.iccmax.cmm.distributed.connect`) and yields a function with the signature
of :func:`appear_cli.softproof.render.render_appearance`. The renderer reaches every worker
once as a :class:`RendererPlugin`: for the profiles engine the primaries' fit, from which each
worker emits the same MID and MVIS profiles into its own temporary folder
(``ProfileRenderer.emit`` is deterministic, so nothing but the fit crosses the network); for
the model engine the (picklable) model renderer itself.

A task (:func:`render_band`) reads one band of the appearance image (the rows of one block of
the local path: the same partition, so every number matches the local run exactly), renders
it and returns the XYZ block (when an XYZ TIFF is written), the 8-bit sRGB preview rows and
their clipped fraction, Y's min / max / sum and the count of MID samples clipped. The client
writes the bands in order as they arrive, with a bounded window of tasks in flight. The
appearance image is read by the workers under its path: with a scheduler the pipeline keeps
its temporary files beside the output PNG (shared with the workers), not in /tmp.
"""

from __future__ import annotations

import contextlib
import hashlib
import pickle
import shutil
import tempfile
import uuid

import numpy as np
from distributed import WorkerPlugin, as_completed, get_worker

from appear_cli.errors import AppearError

#: Bands in flight per worker thread.
BANDS_PER_THREAD = 3


class RendererPlugin(WorkerPlugin):
    """A renderer built once per worker, from a picklable recipe.

    ``("profiles", fit, encoding)`` emits the MID and MVIS profiles of ``fit`` into a
    temporary folder of the worker (removed at teardown); ``("model", renderer)`` uses the
    shipped :class:`~appear_cli.softproof.model.ModelRenderer`.

    Parameters
    ----------
    recipe : tuple
        ``("profiles", fit, encoding)`` or ``("model", renderer)``; its SHA-256 names the plugin.
    """

    idempotent = True

    def __init__(self, recipe: tuple):
        self.recipe = recipe
        digest = hashlib.sha256(pickle.dumps(recipe, protocol=5)).hexdigest()
        self.name = f"appear-renderer-{digest[:20]}"
        self.renderer = None
        self._dir = None

    @classmethod
    def of(cls, engine: str, aib, renderer) -> "RendererPlugin":
        """The plugin that rebuilds ``renderer`` on a worker.

        Parameters
        ----------
        engine : {"profiles", "model"}
            The rendering engine.
        aib : AIB or AIBTable
            Gives the primaries' fit (profiles engine).
        renderer : ProfileRenderer or ModelRenderer
            The local renderer (its MID encoding, or itself for the model engine).

        Returns
        -------
        RendererPlugin
        """
        if engine == "model":
            return cls(("model", renderer))
        return cls(("profiles", aib.fit, renderer.encoding))

    def setup(self, worker):
        """Build the renderer on ``worker`` (Dask calls this once per worker).

        Parameters
        ----------
        worker : distributed.Worker
            The worker (unused: the renderer is kept on the plugin).
        """
        if self.recipe[0] == "model":
            self.renderer = self.recipe[1]
            return
        from appear_cli.softproof.profile_renderer import ProfileRenderer

        self._dir = tempfile.mkdtemp(prefix="appear-renderer-")
        self.renderer = ProfileRenderer.emit(self.recipe[1], self._dir,
                                             encoding=self.recipe[2])

    def teardown(self, worker):
        """Remove the worker's temporary profile folder (Dask calls this at shutdown).

        Parameters
        ----------
        worker : distributed.Worker
            The worker (unused).
        """
        if self._dir is not None:
            shutil.rmtree(self._dir, ignore_errors=True)


def render_band(plugin_name: str, path: str, y0: int, y1: int, n_params: int, light, view,
                white, want_xyz: bool, want_png: bool):
    """One task: rows ``[y0, y1)`` of the appearance image through the worker's renderer.

    Parameters
    ----------
    plugin_name : str
        Name of the worker's :class:`RendererPlugin`.
    path : str
        The appearance TIFF, readable by the worker.
    y0, y1 : int
        The band's rows.
    n_params : int
        BRDF parameters per pixel (the normals follow them).
    light, view : tuple of float
        ``(zenith, azimuth)``, degrees.
    white : array_like, shape (3,)
        The light's white, Y = 1 scale (for the preview).
    want_xyz, want_png : bool
        Whether the XYZ block and the preview rows are returned.

    Returns
    -------
    tuple
        ``(xyz float32 or None, rgb8 or None, clipped fraction, Y min, Y max, Y sum,
        MID samples clipped)``, computed as :func:`render_appearance` does for its block.

    Raises
    ------
    RuntimeError
        A worker without the plugin.
    """
    from appear_cli.io.tiff import open_tiff
    from appear_cli.softproof.render import block_outputs

    plugin = get_worker().plugins.get(plugin_name)
    if plugin is None or plugin.renderer is None:
        raise RuntimeError(f"worker has no renderer {plugin_name}")
    renderer = plugin.renderer
    with open_tiff(path) as reader:
        block = reader.rows(y0, y1)
    before = getattr(renderer, "clipped_samples", 0)
    xyz = np.asarray(renderer(block[..., :n_params], block[..., n_params:n_params + 3],
                              light, view), dtype=np.float64)
    clipped = getattr(renderer, "clipped_samples", 0) - before
    return (*block_outputs(xyz, np.asarray(white), want_xyz, want_png), clipped)


class ClusterRender:
    """``render_appearance`` with the bands rendered on the cluster (see the module).

    Parameters
    ----------
    client : distributed.Client
        The connected client.
    plugin : RendererPlugin
        The renderer registered on the workers.
    """

    def __init__(self, client, plugin: RendererPlugin):
        self.client = client
        self.plugin = plugin

    def __call__(self, appearance_path, light, view, renderer=None, xyz_out=None, png_out=None,
                 rows: int = 128, quiet: bool = True, inputs: tuple = ()):
        from pathlib import Path

        from appear_cli.io.appearance import open_appearance
        from appear_cli.io.tiff import TiffWriter, open_tiff
        from appear_cli.progress import Progress
        from appear_cli.softproof.options import parse_direction
        from appear_cli.softproof.png import PngWriter
        from appear_cli.softproof.render import RenderSummary

        if renderer is None:
            raise ValueError("render_appearance needs a renderer")
        light, view = parse_direction(light, "light"), parse_direction(view, "view")
        inputs = tuple(inputs) + (str(appearance_path),)
        path = str(Path(appearance_path).resolve())
        with open_appearance(appearance_path) as src:
            white = np.asarray(src.info.white)
            n_params = len(src.info.parameters)
            meta = {"format": "appear-xyz", "version": 1, "xyz_scale": 1.0, "white": list(white),
                    "illuminant": src.info.illuminant, "model": src.info.model,
                    "light": list(light), "view": list(view), "engine": renderer.engine}
            width, height = src.width, src.height
        with open_tiff(appearance_path) as tif:
            step = tif.block_rows(rows)   # the local path's blocks (whole segments)
        bands = [(y0, min(y0 + step, height)) for y0 in range(0, height, step)]
        threads = sum(self.client.nthreads().values())
        in_flight = max(2, BANDS_PER_THREAD * threads)
        prefix = f"appear-render-{uuid.uuid4().hex[:12]}"
        clipped = 0.0
        y_min, y_max, y_sum = np.inf, -np.inf, 0.0
        pending, done = {}, {}
        queue = as_completed()
        submitted = written = 0

        def submit():
            nonlocal submitted
            y0, y1 = bands[submitted]
            f = self.client.submit(render_band, self.plugin.name, path, y0, y1, n_params,
                                   light, view, list(white), xyz_out is not None,
                                   png_out is not None, key=f"{prefix}-{submitted}", pure=False)
            pending[f] = submitted
            queue.add(f)
            submitted += 1

        with contextlib.ExitStack() as stack:
            writer = None if xyz_out is None else stack.enter_context(
                TiffWriter(xyz_out, width, height, 3, np.float32, metadata=meta, inputs=inputs))
            preview = None if png_out is None else stack.enter_context(
                PngWriter(png_out, width, height, inputs))
            prog = stack.enter_context(Progress(
                f"rendering light {light[0]:g},{light[1]:g} on Dask", total=height, quiet=quiet))
            try:
                while submitted < min(in_flight, len(bands)):
                    submit()
                for future in queue:
                    done[pending.pop(future)] = future.result()
                    future.release()
                    while written in done:   # in order: the sums add up as the local path's
                        xyz, rgb8, frac, lo, hi, total, mid_clipped = done.pop(written)
                        n = bands[written][1] - bands[written][0]
                        if writer is not None:
                            writer.write(xyz)
                        if preview is not None:
                            preview.write(rgb8)
                            clipped += frac * n
                        y_min, y_max = min(y_min, lo), max(y_max, hi)
                        y_sum += total
                        if hasattr(renderer, "clipped_samples"):
                            renderer.clipped_samples += mid_clipped
                        written += 1
                        prog.advance(n)
                    while submitted < len(bands) and submitted - written < in_flight:
                        submit()
            except BaseException:
                if pending:
                    self.client.cancel(list(pending))
                raise
        summary = RenderSummary(light, view, None if xyz_out is None else str(xyz_out),
                                None if png_out is None else str(png_out),
                                clipped / height if preview is not None else None,
                                y_min, y_max, y_sum / (height * width), renderer.engine)
        summary.thumbnail = None if preview is None else preview.thumb
        return summary


@contextlib.contextmanager
def cluster_render(scheduler: str, engine: str, aib, renderer, quiet: bool = True):
    """Connect to ``scheduler``, ship the renderer once, yield a ``render_appearance``.

    Parameters
    ----------
    scheduler : str
        ``tcp://host:port``, ``local`` or ``local:N``
        (:func:`appear_cli.iccmax.cmm.distributed.connect`).
    engine, aib, renderer
        As :meth:`RendererPlugin.of`.
    quiet : bool, optional
        No progress on stderr.

    Yields
    ------
    ClusterRender

    Raises
    ------
    AppearError
        A scheduler that cannot be reached or a worker that cannot build the renderer.
    """
    from appear_cli.iccmax.cmm.distributed import connect

    with connect(scheduler, quiet) as client:
        plugin = RendererPlugin.of(engine, aib, renderer)
        try:
            client.register_plugin(plugin, name=plugin.name)
        except AppearError:
            raise
        except Exception as exc:
            raise AppearError(f"a Dask worker could not build the renderer ({exc})") from None
        yield ClusterRender(client, plugin)
