"""Min/max decimation of long time series before plotting (every peak kept, far fewer vertices)."""
from __future__ import annotations

import numpy as np

from .._validation import as_float_array, check_count

__all__ = ["minmax_decimate", "DEFAULT_MAX_POINTS"]

#: Vertices per plotted line above which :func:`minmax_decimate` thins a series: 2000 bins of
#: min and max, several per pixel column of a 12-inch-wide figure at 130 dpi.
DEFAULT_MAX_POINTS = 4000


def minmax_decimate(x, y, max_points=DEFAULT_MAX_POINTS):
    """Thin a sampled series to about ``max_points`` vertices, keeping its envelope exactly.

    The samples are split, in order, into ``(max_points - 2) // 2`` contiguous
    bins of (nearly) equal sample count (the partition of ``np.array_split``);
    of each bin the sample holding its
    minimum and the one holding its maximum are kept, in time order (one sample
    if they coincide). The first and last samples are always kept, and so is
    every NaN sample (a line is broken there, as in the full series). So every
    bin's extremes, hence every peak and the data limits, survive; a line drawn
    through the kept samples covers, per bin, the same vertical range as the
    full series. With bins narrower than a pixel column the figure looks the
    same and is drawn from far fewer vertices.

    Parameters
    ----------
    x : array_like, shape (n,)
        Abscissa (time), in sample order.
    y : array_like, shape (n,)
        Ordinate (one line; decimate each line of a plot on its own).
    max_points : int or None
        At most this many samples are returned (>= 4), plus any NaN samples.
        ``None``, or a series with no more samples than this, returns the
        input unchanged.

    Returns
    -------
    x_kept, y_kept : ndarray
        The kept samples (a subset of the input, in the input's order).

    Raises
    ------
    ValueError
        If ``x`` and ``y`` are not 1-D arrays of one length, or ``max_points < 4``.

    Examples
    --------
    >>> t = np.arange(10.0)
    >>> y = np.array([0, 5, 1, 1, -3, 2, 2, 2, 9, 4.0])
    >>> minmax_decimate(t, y, max_points=6)                # two bins: samples 0-4 and 5-9
    (array([0., 1., 4., 5., 8., 9.]), array([ 0.,  5., -3.,  2.,  9.,  4.]))
    >>> minmax_decimate(t, y, max_points=None)[0].size     # untouched
    10
    """
    x = as_float_array(x, "x", allow_nonfinite=True)
    y = as_float_array(y, "y", allow_nonfinite=True)
    if x.ndim != 1 or y.shape != x.shape:
        raise ValueError(f"x and y must be 1-D arrays of one length, got shapes {x.shape} and {y.shape}")
    if max_points is None:
        return x, y
    max_points = check_count(max_points, "max_points", minimum=4)
    n = x.size
    if n <= max_points:
        return x, y
    n_bins = (max_points - 2) // 2          # room for the first and last samples
    widths = np.full(n_bins, n // n_bins)   # the partition of np.array_split: the first n % n_bins one longer
    widths[:n % n_bins] += 1
    starts = np.concatenate([[0], np.cumsum(widths)[:-1]])
    nan = np.isnan(y)
    keep = [np.array([0, n - 1]), np.flatnonzero(nan),
            starts + _bin_arg(np.where(nan, -np.inf, y), starts, widths, np.argmax, -np.inf),
            starts + _bin_arg(np.where(nan, np.inf, y), starts, widths, np.argmin, np.inf)]
    idx = np.unique(np.concatenate(keep))
    return x[idx], y[idx]


def _bin_arg(values, starts, widths, arg, pad):
    """``arg`` (argmin or argmax) of ``values`` in each bin ``[starts[k], starts[k] + widths[k])``, from the bin start.

    Bins are padded to the widest with ``pad`` (a value that never wins), so one
    vectorised ``arg`` over the rows does every bin.
    """
    w = int(widths.max())
    j = np.arange(w)
    mask = j[None, :] < widths[:, None]
    rows = np.full((starts.size, w), pad)
    rows[mask] = values[(starts[:, None] + j[None, :])[mask]]
    return arg(rows, axis=1)
