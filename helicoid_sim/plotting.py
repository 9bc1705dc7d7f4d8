"""
Figures of helicoid_sim results: the only module that imports matplotlib (Agg, headless).

Imported on demand by the CLI (``helicoid-sim sweep --heatmap``), never by the core or the node.

"""

import numpy as np


def heatmap(path: str, x, y, z, x_label: str, y_label: str, value_label: str,
            title: str = '', fmt: str = None) -> None:
    """
    Write a heat map of z over the grid x by y to path (PNG, SVG or PDF by its extension).

    Parameters
    ----------
    path
        The file to write.
    x, y
        The grid's axis values, increasing or decreasing, shape (nx,) and (ny,).
    z
        The values, shape (ny, nx); NaN cells (no value, e.g. never reached the casing) are
        drawn grey.
    x_label, y_label, value_label
        Axis and colour-bar labels (with units).
    title
        The figure's title.
    fmt
        png, svg or pdf; default: by the extension of path (see figure_format).

    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    x, y, z = np.asarray(x, float), np.asarray(y, float), np.asarray(z, float)
    figure, axes = plt.subplots(figsize=(7.0, 5.0), dpi=120, layout='constrained')
    try:
        cmap = matplotlib.colormaps['viridis'].with_extremes(bad='0.75')
        mesh = axes.pcolormesh(_edges(x), _edges(y), np.ma.masked_invalid(z), cmap=cmap,
                               shading='flat')
        figure.colorbar(mesh, ax=axes, label=value_label)
        axes.set_xlabel(x_label)
        axes.set_ylabel(y_label)
        if title:
            axes.set_title(title)
        figure.savefig(path, format=fmt or figure_format(path))
    finally:
        plt.close(figure)


def _edges(centres: np.ndarray) -> np.ndarray:
    """Return cell edges around the given centres (midpoints, ends extended by half a cell)."""
    if centres.size == 1:
        return np.array([centres[0] - 0.5, centres[0] + 0.5])
    mid = 0.5 * (centres[1:] + centres[:-1])
    return np.concatenate(([2 * centres[0] - mid[0]], mid, [2 * centres[-1] - mid[-1]]))


def figure_format(path: str) -> str:
    """Return the figure format of path by its extension (default png)."""
    ext = str(path).rsplit('.', 1)[-1].lower() if '.' in str(path) else 'png'
    return ext if ext in ('png', 'svg', 'pdf') else 'png'
