"""Streaming (O(N) memory) versions of :mod:`spherectl.analysis.metrics` for batch simulation.

:class:`StreamingMetrics` consumes one time sample of the tracking error
``e`` and the torque ``tau`` (shape ``(N, n_ch)``) per call and, at the end,
returns the same numbers as the full-trajectory functions
(:func:`~spherectl.analysis.metrics.rms`, ``max_abs``, ``iae``, ``itae``,
``ise``, ``control_energy`` and both parts of ``chattering_index``) up to
floating-point summation order (tested to 1e-12):

* the trapezoidal integrals add ``0.5 (f_{k-1} + f_k) (t_k - t_{k-1})`` term by term;
* the total variation adds ``|tau_k - tau_{k-1}|``;
* the high-frequency power fraction of the chattering index uses Parseval:
  the total mean-removed power of the boxcar periodogram is
  ``sum (x - mean)^2 / n`` (from running sums of the signal shifted by its
  first sample), and the low-frequency part is the sum of the one-sided
  periodogram bins ``0 < f_m <= cutoff``, ``P_m = 2 |X_m|^2 / n^2``, with the few
  DFT coefficients ``X_m`` accumulated exactly, per row and in sample order
  (so results do not depend on the batch composition). The weights
  ``cos/sin(2 pi m k / n)`` of a block of samples are one tile shared by every
  row, gathered from a table of ``cos/sin(2 pi i / n)`` (computed once per
  ``n``) at the exact integer index ``m k mod n``. The fraction is
  ``1 - low / total``. Memory is ``O(N n_ch 2 M)`` for ``M = floor(cutoff n / fs)``
  bins; the cost is ``2 M`` multiply-adds per sample and channel (e.g. 400 for a
  10 s run at 1 kHz with the default 20 Hz cutoff). Requires a uniform time
  grid (as sampled loops have); pass ``hf=False`` to skip it.

One row's state is one contiguous vector (:data:`ROW_FIELDS`, :data:`ROW_SCALARS`),
so the compiled loop step of :mod:`spherectl.sim.compiled` updates it inside
its row loop (:mod:`spherectl.sim.metrics_kernels`): no recorded ``e``/``tau``,
no copies, no separate metrics pass. Every path (NumPy per sample, numba per
block, inside the compiled step) gives the same bits.
"""
from __future__ import annotations

import numpy as np

from .._backend import use_numba
from .._validation import check_count, check_finite_scalar, check_positive

# one row's state (the layout of spherectl.sim.metrics_kernels.sample; a leaf module, so NumPy needs no numba)
from .metrics_layout import ROW_FIELDS, ROW_SCALARS

__all__ = ["StreamingMetrics", "METRIC_NAMES", "DEFAULT_CHATTER_CUTOFF"]

#: Default cutoff (Hz) separating tracking content from chattering, of the streaming metrics and of
#: :func:`spherectl.analysis.metrics.chattering_index` (defined here, below both: ``analysis`` sits above ``sim``).
DEFAULT_CHATTER_CUTOFF = 20.0

_ACC = {}
_TABLES = {}


def _numba_kernels():
    """The per-row numba kernels (:mod:`spherectl.sim.metrics_kernels`), imported on first use."""
    from . import metrics_kernels

    return metrics_kernels


def _compiled_accumulate():
    """The numba DFT kernel of the HF power fraction (:func:`spherectl.sim.metrics_kernels.dft`)."""
    return _numba_kernels().dft


def dft_tables(n):
    """``cos, sin(2 pi i / n)`` for ``i < n`` (cached per ``n``): every DFT weight is one of them."""
    tab = _TABLES.get(n)
    if tab is None:
        ph = np.arange(n) * (2.0 * np.pi / n)
        tab = _TABLES[n] = (np.cos(ph), np.sin(ph))
        if len(_TABLES) > 8:
            _TABLES.pop(next(iter(_TABLES)))
    return tab


#: Metric arrays produced (name -> description); per-channel arrays have shape (N, n_ch).
METRIC_NAMES = {
    "e_rms": "RMS of e per axis (metrics.rms)",
    "e_rms_total": "RMS of the error-vector norm (metrics.rms(axis_total=True))",
    "e_max": "max |e| per axis (metrics.max_abs)",
    "e_max_total": "max ||e|| (metrics.max_abs(axis_total=True))",
    "e_iae": "integral of |e| (metrics.iae)",
    "e_itae": "integral of (t - t0)|e| (metrics.itae)",
    "e_ise": "integral of e^2 (metrics.ise)",
    "tau_rms": "RMS of tau per axis",
    "tau_max": "max |tau| per axis",
    "tau_energy": "integral of tau^2 (metrics.control_energy)",
    "tau_tv": "total variation rate of tau (chattering_index.total_variation_rate)",
    "tau_hf": "HF power fraction of tau (chattering_index.hf_power_fraction)",
}


class StreamingMetrics:
    """Accumulate tracking/effort metrics sample by sample.

    Parameters
    ----------
    t : ndarray (n_t,)
        The full time grid (known in advance).
    shape : tuple
        Batch shape plus channels of the signals, e.g. ``(N, 3)``.
    t_start : float, optional
        Ignore samples with ``t < t_start`` (and measure ITAE from it), as the metric functions do.
    cutoff : float
        Chattering cutoff (Hz).
    hf : bool
        Compute the HF power fraction (needs a uniform grid).
    buffer : int
        Samples buffered between DFT updates.

    Examples
    --------
    >>> t = np.arange(5) * 0.25                    # 1 s, uniform
    >>> acc = StreamingMetrics(t, (1, 1), hf=False)
    >>> for k in range(t.size):
    ...     acc.update(k, np.full((1, 1), 2.0), np.full((1, 1), 0.5 * k))
    >>> r = acc.result()
    >>> r["e_rms"].tolist(), r["e_iae"].tolist(), r["tau_max"].tolist()
    ([[2.0]], [[2.0]], [[2.0]])
    """

    def __init__(self, t, shape, *, t_start=None, cutoff=DEFAULT_CHATTER_CUTOFF, hf=True, buffer=256):
        t = np.asarray(t, float)
        self.t = t
        self.shape = tuple(shape)
        if t_start is None:
            self.k0, self.origin = 0, float(t[0])
        else:
            t_start = check_finite_scalar(t_start, "t_start")
            keep = np.flatnonzero(t >= t_start)
            if keep.size < 2:
                raise ValueError(f"t_start = {t_start!r} leaves {keep.size} sample(s); at least 2 are needed")
            self.k0, self.origin = int(keep[0]), float(t_start)
        self.n = t.size - self.k0
        self.T = float(t[-1] - t[self.k0])
        self.C = C = self.shape[-1]
        self.R = R = int(np.prod(self.shape[:-1], dtype=np.int64))
        # one row per scenario: the per-channel fields, then the scalars (layout of metrics_kernels.sample)
        self.state = np.zeros((R, len(ROW_FIELDS) * C + len(ROW_SCALARS)))
        self._v = {f: self.state[:, i * C:(i + 1) * C] for i, f in enumerate(ROW_FIELDS)}
        self._v.update({f: self.state[:, len(ROW_FIELDS) * C + i] for i, f in enumerate(ROW_SCALARS)})
        self.hf = bool(hf)
        self.cutoff = check_positive(cutoff, "cutoff")  # cutoff <= 0 would count all power as chattering
        self.nbuf = 0
        if self.hf:
            dt = np.diff(t[self.k0:])
            if np.ptp(dt) > 1e-9 * np.mean(dt):
                raise ValueError("the HF power fraction needs a uniform time grid (pass hf=False)")
            fs = 1.0 / float(np.mean(dt))
            if self.cutoff >= fs / 2:
                raise ValueError(f"cutoff = {cutoff} Hz must be below the Nyquist frequency fs/2 = {fs / 2} Hz")
            f = np.fft.rfftfreq(self.n, 1.0 / fs)  # the grid scipy.signal.periodogram uses
            self.bins = np.flatnonzero((f > 0) & (f <= self.cutoff))  # 1, 2, ..., M (f ascends from 0)
            self.fs = fs
            self.B = check_count(buffer, "buffer")
            self.buf = np.empty((self.B, R, C))
            self.X = np.zeros((R, C, 2 * self.bins.size))  # per row and channel: Re X_m, then Im X_m
            self.j = 0  # kept samples already in X
        else:
            self.bins = np.zeros(0, np.int64)
            self.X = np.zeros((R, C, 0))

    def _rows(self, a):
        return np.reshape(a, (self.R, self.C))

    def update(self, k, e, tau):
        """Add sample ``k`` of ``e`` and ``tau`` (shape ``shape``)."""
        if k < self.k0:
            return
        v = self._v
        e, tau = self._rows(e), self._rows(tau)
        ae = np.abs(e)
        e2 = e * e
        tau2 = tau * tau
        ne2 = np.sum(e2, axis=-1)
        te = ae * (self.t[k] - self.origin)
        if self.R and self.state[0, -2]:  # has_prev (every row alike on this path)
            h = 0.5 * (self.t[k] - self.t[k - 1])
            v["abs_e"] += (v["p_ae"] + ae) * h
            v["sq_e"] += (v["p_e2"] + e2) * h
            v["tabs_e"] += (v["p_te"] + te) * h
            v["sq_tau"] += (v["p_tau2"] + tau2) * h
            v["sq_e_tot"] += (v["p_ne2"] + ne2) * h
            v["tv"] += np.abs(tau - v["p_tau"])
        np.maximum(v["max_e"], ae, out=v["max_e"])
        np.maximum(v["max_tau"], np.abs(tau), out=v["max_tau"])
        np.maximum(v["max_e_tot"], np.sqrt(ne2), out=v["max_e_tot"])
        v["p_ae"][...], v["p_e2"][...], v["p_te"][...], v["p_tau2"][...] = ae, e2, te, tau2
        v["p_ne2"][...], v["p_tau"][...] = ne2, tau
        v["has_prev"][...] = 1.0
        if self.hf:
            if self.R and not self.state[0, -1]:
                v["shift"][...] = tau
                v["has_shift"][...] = 1.0
            d = tau - v["shift"]
            v["s1"] += d
            v["s2"] += d * d
            self.buf[self.nbuf] = d
            self.nbuf += 1
            if self.nbuf == self.B:
                self._flush()

    def update_block(self, k0, e, tau):
        """Add samples ``k0, k0 + 1, ...``: ``e``, ``tau`` of shape ``shape[:-1] + (nb, n_ch)`` (time on
        axis -2, as the engine's blocks hold them).

        The same numbers as :meth:`update` per sample, bit for bit: compiled (numba, when
        :func:`spherectl._backend.use_numba` says so) row by row with the same arithmetic in the same
        order (no copies of ``e`` and ``tau``), else :meth:`update` sample by sample.
        """
        e = np.asarray(e, float)
        tau = np.asarray(tau, float)
        nb = e.shape[-2]
        skip = max(0, self.k0 - k0)
        if not use_numba() or skip >= nb:
            for j in range(skip, nb):
                self.update(k0 + j, e[..., j, :], tau[..., j, :])
            return
        _, origin, hf, S, X, W = self.compiled_args(k0 + skip, nb - skip)[:6]
        E = e.reshape((self.R,) + e.shape[-2:])[:, skip:]
        TAU = tau.reshape((self.R,) + tau.shape[-2:])[:, skip:]
        _numba_kernels().block(E, TAU, self.t, k0 + skip, origin, hf, S, X, W)

    def weights(self, k, nb, out=None):
        """DFT weights ``(nb, 2 M)`` of the samples ``k`` to ``k + nb - 1`` (all at or after the window start).

        Row ``j``: ``cos(2 pi m kk / n)`` for the bins ``m``, then ``sin``, with ``kk = k + j - k0`` the
        index of the sample in the window, taken from :func:`dft_tables` (no trigonometry per call).
        """
        M = self.bins.size
        W = np.empty((nb, 2 * M)) if out is None else out
        if not M:
            return W
        cos_tab, sin_tab = dft_tables(self.n)
        if use_numba():
            _numba_kernels().tile(cos_tab, sin_tab, int(self.bins[0]), M, self.n, k - self.k0, nb, W)
        else:
            idx = np.outer(np.arange(k - self.k0, k - self.k0 + nb), self.bins) % self.n  # exact integers
            W[:, :M], W[:, M:] = cos_tab[idx], sin_tab[idx]
        return W

    def compiled_args(self, kb, nb, tile=True):
        """The metric arguments of a compiled pass over the samples ``kb`` to ``kb + nb - 1`` (each row once):
        ``(k0, origin, hf, state, X, W, cos_tab, sin_tab, b0)``; ``state`` and ``X`` are updated in place
        by the pass (:func:`spherectl.sim.metrics_kernels.block`, or the compiled loop step).

        ``tile``: ``W`` holds the block's DFT weights, one tile shared by every row (rows before the
        window start unused); else ``W`` is empty and each sample reads its weights from the tables
        (``cos_tab``, ``sin_tab``; first bin ``b0``): cheaper for a few rows. The same values either way.
        """
        self._flush()
        M = self.bins.size
        lo = max(kb, self.k0)
        if self.hf:
            cos_tab, sin_tab = dft_tables(self.n)
        else:
            cos_tab = sin_tab = np.zeros(1)
        b0 = int(self.bins[0]) if M else 1
        W = np.empty((nb if tile else 0, 2 * M)) if self.hf else np.zeros((0, 0))
        if self.hf and lo < kb + nb:
            if tile:
                self.weights(lo, kb + nb - lo, out=W[lo - kb:])
            self.j += kb + nb - lo
        return self.k0, self.origin, self.hf, self.state, self.X, W, cos_tab, sin_tab, b0

    def _flush(self):
        b = self.nbuf
        if not self.hf or not b:
            return
        if self.bins.size:
            W = self.weights(self.k0 + self.j, b)
            if use_numba():
                _numba_kernels().dft_rows(self.X, W, self.buf[:b])
            else:
                for k in range(b):
                    self.X += W[k] * self.buf[k][:, :, None]
        self.j += b
        self.nbuf = 0

    def result(self):
        """Dictionary of metric arrays (see :data:`METRIC_NAMES`)."""
        T = self.T
        v = self._v
        shp, shp0 = self.shape, self.shape[:-1]
        out = {
            "e_rms": np.sqrt(v["sq_e"] / T).reshape(shp),
            "e_rms_total": np.sqrt(v["sq_e_tot"] / T).reshape(shp0),
            "e_max": v["max_e"].reshape(shp).copy(),
            "e_max_total": v["max_e_tot"].reshape(shp0).copy(),
            "e_iae": v["abs_e"].reshape(shp).copy(),
            "e_itae": v["tabs_e"].reshape(shp).copy(),
            "e_ise": v["sq_e"].reshape(shp).copy(),
            "tau_rms": np.sqrt(v["sq_tau"] / T).reshape(shp),
            "tau_max": v["max_tau"].reshape(shp).copy(),
            "tau_energy": v["sq_tau"].reshape(shp).copy(),
            "tau_tv": (v["tv"] / T).reshape(shp),
        }
        if self.hf:
            self._flush()
            n = self.n
            s1, s2 = v["s1"], v["s2"]
            total = (s2 - s1 * s1 / n) / n
            M = self.bins.size
            # bins on axis 0, (row, channel) in columns: the reduction order of the time-major accumulator
            Xc = np.ascontiguousarray(self.X.reshape(self.R * self.C, 2 * M).T)
            re, im = Xc[:M], Xc[M:]
            low = (2.0 / (n * n)) * np.sum(re * re + im * im, axis=0).reshape(self.R, self.C)
            flat = np.sqrt(np.maximum(total, 0.0)) <= 1e-12 * v["max_tau"]
            frac = np.where(flat, 0.0, 1.0 - low / np.where(flat, 1.0, total))
            out["tau_hf"] = np.clip(frac, 0.0, 1.0).reshape(shp)
        return out
