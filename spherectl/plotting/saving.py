"""Writing figures to files: the layout is computed once and shared by every format."""
from __future__ import annotations

import contextlib

from .._validation import check_positive

__all__ = ["save_figure", "layout_once"]


def _all_axes(fig):
    """Every Axes of ``fig``, insets (child axes) included, each parent before its insets."""
    out, todo = [], list(fig.axes)
    while todo:
        ax = todo.pop()
        out.append(ax)
        todo.extend(ax.child_axes)
    return out


@contextlib.contextmanager
def layout_once(fig, dpi):
    """Lay ``fig`` out once at ``dpi`` and keep that layout while the block runs.

    Matplotlib's ``savefig`` draws a figure with a layout engine twice per
    format (a layout draw, then the real one) and lays it out again each time.
    Inside this block the figure's layout engine (constrained layout in every
    spherectl figure) has run once, at the resolution of the raster output,
    and is then switched off, and every Axes title keeps the position that
    layout gave it; so each ``savefig`` is a single draw. On exit the engine,
    the title placement and the figure's dpi are restored, so later draws lay
    the figure out again as before. (Title placement uses matplotlib's private
    ``Axes._update_title_position`` and ``_autotitlepos``; the tests compare the
    PNG with matplotlib's own, so a change there fails a test instead of
    changing a figure.)

    The PNG written inside the block is pixel for pixel the one ``savefig``
    writes without it (the same layout at the same dpi); a vector format uses
    that layout instead of one recomputed at 72 dpi (Axes positions agree
    within 1.5 pt).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    dpi : float
        Resolution (dots per inch) at which to compute the layout: the raster
        output's.

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> fig = Figure(layout="constrained")
    >>> ax = fig.add_subplot()
    >>> _ = ax.plot([0, 1], [0, 1]), ax.set_title("a line")
    >>> with layout_once(fig, 100):
    ...     fig.get_layout_engine() is None
    True
    >>> type(fig.get_layout_engine()).__name__
    'ConstrainedLayoutEngine'
    """
    import matplotlib as mpl
    from matplotlib.figure import Figure

    if not isinstance(fig, Figure):
        raise TypeError(f"fig must be a matplotlib Figure, got {type(fig).__name__}")
    dpi = check_positive(dpi, "dpi")
    engine = fig.get_layout_engine()
    if engine is None:
        yield fig
        return
    old_dpi = fig.get_dpi()
    axes = _all_axes(fig)
    title_modes = [ax._autotitlepos for ax in axes]
    try:
        fig.set_dpi(dpi)
        engine.execute(fig)               # positions every Axes, suptitle and colorbar
        renderer = fig._get_renderer()
        for ax in axes:                   # title positions as a draw would compute them from that layout
            ax._update_title_position(renderer)   # (parents before their insets: _all_axes' order)
            ax._autotitlepos = False
        with mpl.rc_context({"figure.autolayout": False, "figure.constrained_layout.use": False}):
            fig.set_layout_engine(None)
        yield fig
    finally:
        for ax, mode in zip(axes, title_modes):
            ax._autotitlepos = mode
        fig.set_layout_engine(engine)
        fig.set_dpi(old_dpi)


def save_figure(fig, path_stem, formats=("png", "svg"), dpi=130):
    """Save ``fig`` as ``path_stem.png`` and ``path_stem.svg`` (one file per format); returns the paths written.

    The layout is computed once for all formats (:func:`layout_once`): the PNG
    is the one ``fig.savefig(path, dpi=dpi)`` writes, in about half the time
    for the pair.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path_stem : str or path-like
        Path without the extension.
    formats : sequence of str
        File formats (extensions) matplotlib can write.
    dpi : float
        Resolution of raster formats and of rasterised artists in vector formats.

    Returns
    -------
    list of str

    Examples
    --------
    >>> import tempfile, os
    >>> from matplotlib.figure import Figure
    >>> fig = Figure(layout="constrained")
    >>> _ = fig.add_subplot().plot([0, 1], [1, 0])
    >>> with tempfile.TemporaryDirectory() as d:
    ...     [os.path.basename(p) for p in save_figure(fig, os.path.join(d, "line"))]
    ['line.png', 'line.svg']
    """
    if isinstance(formats, str):
        raise TypeError(f"formats must be a sequence of format names such as ('png', 'svg'), got {formats!r}")
    paths = []
    with layout_once(fig, dpi):
        for fmt in formats:
            p = f"{path_stem}.{fmt}"
            fig.savefig(p, dpi=dpi)
            paths.append(p)
    return paths
