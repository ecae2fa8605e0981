"""A static HTML report (``index.html``) of images, tables and notes, and the demo's plots.

The report is a list of sections; each section has a heading and blocks: paragraphs,
tables (header + rows) and figures (an image path relative to the report, a caption).
A figure is a ``plot`` (a chart with axes and labels: shown at its own size, never
enlarged, shrunk only to fit the page) or a ``map`` (an image whose pixels are data:
scaled without smoothing, so each pixel stays visible).
Everything is escaped; the output depends only on the content (no dates), so the same
run gives the same bytes.
"""

from __future__ import annotations

import html
from dataclasses import dataclass, field

import numpy as np


@dataclass
class Section:
    """One section of the report: ``add_text``, ``add_table``, ``add_figure`` append blocks.

    Each ``add_*`` method returns the section, so calls chain.

    Parameters
    ----------
    title : str
        The section's heading.
    blocks : list, optional
        ``(kind, data)`` blocks, in order (made by the ``add_*`` methods).
    """

    title: str
    blocks: list = field(default_factory=list)

    def add_text(self, text: str) -> "Section":
        """A paragraph.

        Parameters
        ----------
        text : str
            Its text (escaped when rendered).

        Returns
        -------
        Section
            This section.
        """
        self.blocks.append(("text", str(text)))
        return self

    def add_table(self, header, rows, caption: str = "") -> "Section":
        """A table.

        Parameters
        ----------
        header : sequence
            The column headings.
        rows : sequence of sequence
            The rows; floats are written with 4 significant digits (non-finite ones as ``-``).
        caption : str, optional
            Shown below the table.

        Returns
        -------
        Section
            This section.
        """
        self.blocks.append(("table", ([str(h) for h in header], [[_cell(c) for c in r] for r in rows],
                                      str(caption))))
        return self

    def add_figure(self, src: str, caption: str = "", width: int | None = None,
                   kind: str = "plot") -> "Section":
        """One figure; ``kind`` ``"plot"`` (natural size) or ``"map"`` (pixels kept sharp, ``width``).

        Parameters
        ----------
        src : str
            The image's path relative to the report.
        caption : str, optional
            Shown below it (and its alt text).
        width : int, optional
            Display width in pixels of a map (a plot ignores it).
        kind : str, optional
            One of :data:`FIGURE_KINDS`.

        Returns
        -------
        Section
            This section.

        Raises
        ------
        ValueError
            An unknown kind.
        """
        self.blocks.append(("figure", (str(src), str(caption), width, _kind(kind))))
        return self

    def add_link(self, href: str, text: str, note: str = "") -> "Section":
        """A paragraph with a link to another page of the report (``viewer.html``) and a note.

        Parameters
        ----------
        href : str
            The page's path relative to the report.
        text : str
            The link's text (bold).
        note : str, optional
            Text after the link.

        Returns
        -------
        Section
            This section.
        """
        self.blocks.append(("link", (str(href), str(text), str(note))))
        return self

    def add_figures(self, items, width: int | None = None, kind: str = "plot") -> "Section":
        """Several figures side by side: ``items`` of (src, caption).

        Parameters
        ----------
        items : iterable of tuple of (str, str)
            ``(src, caption)`` of each figure.
        width, kind : optional
            As :meth:`add_figure`, for every figure.

        Returns
        -------
        Section
            This section.
        """
        self.blocks.append(("figures", ([(str(s), str(c)) for s, c in items], width, _kind(kind))))
        return self


def _kind(kind: str) -> str:
    if kind not in FIGURE_KINDS:
        raise ValueError(f"figure kind {kind!r}: use one of {', '.join(FIGURE_KINDS)}")
    return kind


#: Figure kinds and their CSS class.
FIGURE_KINDS = ("plot", "map")


def _cell(value) -> str:
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if not np.isfinite(v):
            return "-"
        return f"{v:.4g}" if abs(v) >= 1e-3 or v == 0 else f"{v:.2e}"
    return str(value)


_STYLE = """
body { font-family: sans-serif; max-width: 1100px; margin: 2em auto; padding: 0 1em; color: #222; }
h1 { font-size: 1.6em; } h2 { font-size: 1.25em; border-bottom: 1px solid #ccc; padding-top: .6em; }
table { border-collapse: collapse; margin: .6em 0 1em 0; font-size: .9em; }
th, td { border: 1px solid #bbb; padding: .25em .6em; text-align: right; }
th { background: #eee; } td:first-child, th:first-child { text-align: left; }
figure { display: inline-block; margin: .4em 1em .8em 0; vertical-align: top; }
figcaption { font-size: .85em; color: #444; max-width: 520px; }
img { border: 1px solid #ccc; max-width: 100%; height: auto; }
img.map { image-rendering: pixelated; }
caption { caption-side: bottom; font-size: .85em; color: #555; text-align: left; }
"""


def render_html(title: str, intro: str, sections) -> str:
    """The whole page as text.

    Parameters
    ----------
    title : str
        The page's title and top heading.
    intro : str
        The paragraph below it.
    sections : iterable of Section
        The sections, in order.

    Returns
    -------
    str
        The HTML (everything escaped; deterministic).
    """
    e = html.escape
    out = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
           f"<title>{e(title)}</title>", f"<style>{_STYLE}</style>", "</head>", "<body>",
           f"<h1>{e(title)}</h1>", f"<p>{e(intro)}</p>"]
    for sec in sections:
        out.append(f"<h2>{e(sec.title)}</h2>")
        for kind, data in sec.blocks:
            if kind == "text":
                out.append(f"<p>{e(data)}</p>")
            elif kind == "table":
                header, rows, caption = data
                out.append("<table>")
                if caption:
                    out.append(f"<caption>{e(caption)}</caption>")
                out.append("<tr>" + "".join(f"<th>{e(h)}</th>" for h in header) + "</tr>")
                for r in rows:
                    out.append("<tr>" + "".join(f"<td>{e(c)}</td>" for c in r) + "</tr>")
                out.append("</table>")
            elif kind == "figure":
                src, caption, width, fkind = data
                out.append(_figure(src, caption, width, fkind))
            elif kind == "link":
                href, text, note = data
                out.append(f'<p><a href="{e(href, quote=True)}"><strong>{e(text)}</strong></a>'
                           + (f" {e(note)}" if note else "") + "</p>")
            elif kind == "figures":
                items, width, fkind = data
                out.append("<div>" + "".join(_figure(s, c, width, fkind) for s, c in items) + "</div>")
    out += ["</body>", "</html>", ""]
    return "\n".join(out)


def _figure(src, caption, width, kind="plot") -> str:
    """A plot is shown at its own pixel size (``width`` ignored: shrinking makes labels unreadable);
    a map at ``width`` with sharp pixels."""
    e = html.escape
    w = f' width="{int(width)}"' if (width and kind == "map") else ""
    return (f'<figure><a href="{e(src, quote=True)}"><img class="{kind}" src="{e(src, quote=True)}"{w} '
            f'alt="{e(caption, quote=True)}"></a><figcaption>{e(caption)}</figcaption></figure>')


def write_report(path, title: str, intro: str, sections) -> None:
    """Write ``index.html`` atomically.

    Parameters
    ----------
    path : str or os.PathLike
        The output file.
    title, intro, sections
        As :func:`render_html`.
    """
    from appear_cli.fileio import write_text

    write_text(path, render_html(title, intro, sections))


# --- plots ----------------------------------------------------------------------------------

def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path) -> None:
    from appear_cli.fileio import atomic_output

    plt = _pyplot()
    fig.tight_layout()
    with atomic_output(path) as tmp:
        fig.savefig(tmp, format="png", dpi=100, metadata={"Software": None})
    plt.close(fig)


def plot_map(path, values, title: str, label: str, cmap: str = "viridis", pitch_mm: float | None = None) -> None:
    """A scalar map (height, slope angle) with a colour bar; axes in mm when ``pitch_mm`` is given.

    Row 0 is drawn at the top and the y axis runs up the image, as the project's image axes do
    (``appear_cli.softproof.normals``: y towards row 0; the light's azimuth 90 is the top of the image).

    Parameters
    ----------
    path : str or os.PathLike
        The PNG written (atomically).
    values : ndarray, shape (H, W)
        The map.
    title : str
        The plot's title.
    label : str
        The colour bar's label (with the unit).
    cmap : str, optional
        A matplotlib colour map name.
    pitch_mm : float, optional
        The pixel pitch, mm (None: axes in pixels).
    """
    plt = _pyplot()
    h, w = values.shape
    fig, ax = plt.subplots(figsize=(7.0, 7.0 * h / w + 0.8))
    extent = None if pitch_mm is None else (0, w * pitch_mm, 0, h * pitch_mm)
    im = ax.imshow(values, cmap=cmap, interpolation="nearest", extent=extent)
    ax.set_title(title)
    if pitch_mm is not None:
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm, up the image)")
    fig.colorbar(im, ax=ax, label=label, shrink=0.8)
    _save(fig, path)


def plot_profiles(path, x, curves, title: str, xlabel: str, ylabel: str, shade=None,
                  pairs: bool = False) -> None:
    """Line plot of several curves ``[(label, y), ...]`` over ``x``; ``shade``: [(x0, x1, text)].

    ``pairs``: the curves come in pairs (measured, estimated): each pair shares a colour, the
    second of it dashed.

    Parameters
    ----------
    path : str or os.PathLike
        The PNG written (atomically).
    x : array_like, shape (n,)
        The abscissae.
    curves : sequence of tuple of (str, array_like)
        ``(label, y)`` of each curve, y of shape (n,).
    title, xlabel, ylabel : str
        The plot's title and axis labels.
    shade : sequence of tuple of (float, float, str), optional
        ``(x0, x1, text)`` bands shaded behind the curves and labelled above the axes.
    pairs : bool, optional
        Draw the curves as (measured, estimated) pairs.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8.0, 4.2))
    for x0, x1, text in shade or ():
        ax.axvspan(x0, x1, color="0.92", zorder=0)
        ax.text((x0 + x1) / 2, 1.0, text, transform=ax.get_xaxis_transform(), ha="center",
                va="bottom", fontsize=8)
    for k, (label, y) in enumerate(curves):
        style = {"color": f"C{k // 2}", "ls": "--" if k % 2 else "-"} if pairs else {}
        ax.plot(x, y, label=label, lw=1.3, **style)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, pad=16)
    ax.legend(fontsize=8, ncol=2)
    ax.grid(alpha=0.3)
    _save(fig, path)


def relative_paths(obj, base):
    """``obj`` with every path string below ``base`` made relative to it (portable summaries).

    Parameters
    ----------
    obj : dict, list, str or other
        A summary (nested dicts and lists); other values are kept.
    base : str or path_like
        The output folder.

    Returns
    -------
    object
        The same structure, paths below ``base`` relative to it.
    """
    prefix = str(base).rstrip("/") + "/"
    if isinstance(obj, dict):
        return {k: relative_paths(v, base) for k, v in obj.items()}
    if isinstance(obj, list):
        return [relative_paths(v, base) for v in obj]
    if isinstance(obj, str) and obj.startswith(prefix):
        return obj[len(prefix):]
    return obj
