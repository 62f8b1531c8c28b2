"""Turning report figures into embedded images, and drawing them cheaply.

- :func:`encode`: a figure -> an image the page embeds (PNG reduced to a 256-colour palette,
  or SVG), with what the legibility rules need: the resolution and the smallest text on it.
- :func:`minmax_decimate`: a long series cut to two points (min and max) per pixel column, so
  drawing costs what the figure can show, not what the window holds (as MNE's browser does).
- :func:`progress_to` and :func:`current_progress`: the progress callback of the renders in a
  ``with`` block (a context variable, so a pipeline that renders needs no extra argument).

Legibility rules (issue 18): every figure is embedded at :data:`MIN_DPI` dots per inch or more
and no text on it is smaller than :data:`MIN_FONT_PT` points; :func:`encode` records both as
measured on the figure, and the page carries them as ``data-dpi`` and ``data-min-font-pt``.
"""

from __future__ import annotations

import base64
import contextvars
import io
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["MIN_DPI", "MIN_FONT_PT", "Encoded", "current_progress", "encode", "min_font_pt",
           "minmax_decimate", "progress_to"]

#: Lowest resolution a figure is embedded at (dots per inch).
MIN_DPI = 100
#: Smallest text allowed on a figure (points, at the embedded resolution).
MIN_FONT_PT = 8.0

Progress = Callable[[int, int], None]
_PROGRESS: contextvars.ContextVar[Progress | None] = contextvars.ContextVar("eegctl_report_progress",
                                                                            default=None)


@contextmanager
def progress_to(callback: Progress | None) -> Iterator[None]:
    """Within the block, reports rendered in this thread call ``callback(figures done, total)``
    after each figure (unless given a callback of their own)."""
    token = _PROGRESS.set(callback)
    try:
        yield
    finally:
        _PROGRESS.reset(token)


def current_progress() -> Progress | None:
    """The callback set by the innermost :func:`progress_to`, or None."""
    return _PROGRESS.get()


@dataclass(frozen=True)
class Encoded:
    """An embedded image: its data URI, size in pixels, resolution and smallest text."""

    src: str
    width: int
    height: int
    dpi: float
    min_font_pt: float | None  # None: no text on the figure


def min_font_pt(fig: Any) -> float | None:
    """The size in points of the smallest visible, non-empty text of a figure (a tick label
    outside the view counts too: it has its visible neighbours' size)."""
    from matplotlib.text import Text

    sizes = [t.get_fontsize() for t in fig.findobj(Text) if t.get_visible() and t.get_text().strip()]
    return float(min(sizes)) if sizes else None


def encode(fig: Any, *, fmt: str = "png", dpi: float = 110) -> Encoded:
    """Draw ``fig`` and return it as an embeddable image.

    ``fmt="png"``: drawn by Agg at ``dpi`` and reduced to an adaptive 256-colour palette
    (Pillow's fast octree; antialiased lines on white keep their look) and saved optimized:
    about a third of matplotlib's RGBA PNG. ``fmt="svg"``: vector (text as text), for figures
    with few artists where it is smaller.
    """
    if dpi < MIN_DPI:
        raise ValueError(f"figures are embedded at {MIN_DPI} dpi or more, got {dpi}.")
    buf = io.BytesIO()
    if fmt == "svg":
        fig.savefig(buf, format="svg", dpi=dpi, facecolor="white", metadata={"Date": None})
        data, mime = buf.getvalue(), "image/svg+xml"
        width, height = (round(v * dpi) for v in fig.get_size_inches())
    elif fmt == "png":
        from PIL import Image

        canvas = fig.canvas
        fig.set_dpi(dpi)
        canvas.draw()
        rgba = np.asarray(canvas.buffer_rgba())
        img = Image.fromarray(np.ascontiguousarray(rgba[..., :3])).quantize(
            colors=256, method=Image.Quantize.FASTOCTREE)
        img.save(buf, format="png", dpi=(dpi, dpi))  # (optimize: 6 % smaller, 6 x slower)
        data, mime = buf.getvalue(), "image/png"
        height, width = rgba.shape[:2]
    else:
        raise ValueError(f"figure format must be 'png' or 'svg', got {fmt!r}.")
    src = f"data:{mime};base64," + base64.b64encode(data).decode("ascii")
    return Encoded(src=src, width=int(width), height=int(height), dpi=float(dpi),
                   min_font_pt=min_font_pt(fig))


def minmax_decimate(x: np.ndarray, y: np.ndarray, n_bins: int) -> tuple[np.ndarray, np.ndarray]:
    """At most ``2 * n_bins`` points of the line (x, y) that draw like it at ``n_bins`` pixel
    columns: per column, its minimum and maximum in time order (MNE's browser draws long
    traces the same way). A series with fewer points is returned unchanged.

    Parameters
    ----------
    x, y : ndarray, shape (n,)
        Increasing x (time) and values.
    n_bins : int
        Pixel columns the line spans.
    """
    x, y = np.asarray(x), np.asarray(y)
    n = y.size
    if n_bins < 1 or n <= 2 * n_bins:
        return x, y
    size = -(-n // n_bins)  # points per column (the last column may hold fewer)
    flat = np.full(size * n_bins, np.nan)
    flat[:n] = np.where(np.isfinite(y), y, np.nan)
    cols = flat.reshape(n_bins, size)
    empty = np.isnan(cols).all(axis=1)
    cols[empty, 0] = 0.0  # (no finite value: the column keeps its first point)
    first = np.arange(n_bins) * size
    both = np.concatenate([first + np.nanargmin(cols, axis=1), first + np.nanargmax(cols, axis=1)])
    both = np.unique(both[both < n])
    return x[both], y[both]
