"""Figures of particle libraries."""

from __future__ import annotations

import math

from matplotlib.figure import Figure


def plot_library(library, ncols: int = 5, panel_size: float = 2.0, title: str | None = None):
    """Draw every contour of a library in a grid, labelled with its measured indices.

    Contours are drawn in millimetres on equal axes with one common scale, so sizes and
    elongations compare across panels. Returns a ``matplotlib.figure.Figure`` (no
    pyplot state); save it with ``fig.savefig(path)``.
    """
    n = len(library)
    if n == 0:
        raise ValueError("the library is empty: nothing to draw")
    ncols = max(1, min(int(ncols), n))
    nrows = math.ceil(n / ncols)
    fig = Figure(figsize=(panel_size * ncols, panel_size * nrows + (0.4 if title else 0.0)))
    axes = fig.subplots(nrows, ncols, squeeze=False)
    half = 1e3 * float(abs(library.contours).max()) * 1.05
    for i, ax in enumerate(axes.ravel()):
        ax.set_axis_off()
        if i >= n:
            continue
        c = 1e3 * library.contours[i]
        ax.fill(c[:, 0], c[:, 1], color="0.85", lw=0)
        ax.plot(c[:, 0], c[:, 1], color="k", lw=0.6)
        ax.set_xlim(-half, half)
        ax.set_ylim(-half, half)
        ax.set_aspect("equal")
        ei, rd, rg = library.measured[i]
        fd = library.fractal_dimension[i]
        ax.set_title(f"EI {ei:.3f}  Rd {rd:.3f}\nRg {rg:.4f}  $F_D$ {fd:.3f}", fontsize=7)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return fig
