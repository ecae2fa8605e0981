"""The contact sheet of a light sweep (seed 5.3, Fig. 5.2: one preview per light direction).
"""

from __future__ import annotations

import numpy as np


def contact_sheet(path, images, titles, heading: str = "", inputs: tuple = (),
                  max_side: int = 480) -> None:
    """A PNG grid of preview images (8-bit RGB arrays) with a title under each (matplotlib Agg).

    Parameters
    ----------
    path : path
        The PNG file, written atomically.
    images : sequence of ndarray, shape (h, w, 3)
        The previews, uint8, all of one size.
    titles : sequence of str
        One title per image.
    heading : str, optional
        The sheet's heading.
    inputs : tuple of str, optional
        Input paths the output may not overwrite.
    max_side : int, optional
        Images are subsampled to at most this many pixels a side.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from appear_cli.fileio import atomic_output

    n = len(images)
    cols = min(n, 3)
    rows = -(-n // cols)
    h, w = images[0].shape[:2]
    step = max(1, int(np.ceil(max(h, w) / max_side)))
    aspect = h / w
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 3.6 * aspect * rows + 0.9),
                             squeeze=False, facecolor="#c8c8c8")   # grey: clipped white stays visible
    for k, ax in enumerate(axes.ravel()):
        if k < n:
            ax.imshow(images[k][::step, ::step], interpolation="nearest")
            ax.set_title(titles[k], fontsize=9)
            ax.set_xticks([])
            ax.set_yticks([])
            for spine in ax.spines.values():
                spine.set_color("black")
        else:
            ax.set_axis_off()
    if heading:
        fig.suptitle(heading, fontsize=11)
    fig.tight_layout()
    with atomic_output(path, inputs) as tmp:
        fig.savefig(tmp, format="png", dpi=100, metadata={"Software": None})
    plt.close(fig)
