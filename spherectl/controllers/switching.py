"""Switching laws of the sliding-mode controllers.

One kernel covers all of them::

    tau_sw = K * psi(S) + Kv * S

with ``psi`` one of ``sign(S)``, ``sat(S / phi)`` (boundary layer of width
``phi``), ``tanh(S / phi)``. ``Kv = 0`` is the classical switching term;
``Kv > 0`` is the paper's "modified PD" switching of eq. (35),
``K sgn(S) + Kv S`` (ERRATA), whose ``Kv S = Kv (edot + lambda e)`` is a PD
action on the error.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ..blocks import Kernel, make_block, param, port
from .common import check_signal_name

__all__ = ["switching_law", "modified_pd_switching", "SwitchingKernel", "LAWS"]

LAWS = ("sign", "sat", "tanh")


def switching_function(S, law, phi):
    """``psi(S)``: ``sign(S)``, ``clip(S/phi, -1, 1)`` or ``tanh(S/phi)``."""
    return _PSI[law](S, phi)


def psi_sign(S, phi):
    """``sign(S)`` (an elementwise law; ``phi`` unused)."""
    return np.sign(S)


def psi_sat(S, phi):
    """``clip(S / phi, -1, 1)``: the boundary-layer saturation."""
    return np.clip(S / phi, -1.0, 1.0)


def psi_tanh(S, phi):
    """``tanh(S / phi)``."""
    return np.tanh(S / phi)


_PSI = {"sign": psi_sign, "sat": psi_sat, "tanh": psi_tanh}


def _law_sign(S, K, phi, Kv):
    return K * psi_sign(S, phi) + Kv * S


def _law_sat(S, K, phi, Kv):
    return K * psi_sat(S, phi) + Kv * S


def _law_tanh(S, K, phi, Kv):
    return K * psi_tanh(S, phi) + Kv * S


_LAWS = {"sign": _law_sign, "sat": _law_sat, "tanh": _law_tanh}


@dataclasses.dataclass(frozen=True)
class SwitchingKernel(Kernel):
    """``tau_sw = K psi(S) + Kv S``; input ``S``; ``law`` picks ``psi`` (a structural field)."""

    law: str = param(structural=True, choices=LAWS, doc="psi: 'sign', 'sat' (S/phi clipped) or 'tanh'")
    K: np.ndarray = param(axis=True, rule="nonnegative", doc="switching gain (N m)")
    phi: np.ndarray = param(axis=True, rule="positive", doc="boundary-layer width (rad/s)")
    Kv: np.ndarray = param(axis=True, rule="nonnegative", doc="linear gain (N m s/rad)")

    inputs, outputs = (port("S"),), (port("tau_sw"),)

    @property
    def discontinuous(self):
        return self.law == "sign"

    def law_function(self, kind):
        return _LAWS[self.law] if kind == "output" else None

    def linear_standin(self, block, *, fit=0.1):
        """``sign`` becomes ``sat`` with the same ``K``, ``phi`` and ``Kv`` (smooth laws stay: None)."""
        if self.law != "sign":
            return None
        return switching_law(self.K, law="sat", phi=self.phi, Kv=self.Kv, input=block.input_labels[0].split("[")[0],
                             name=block.name, dt=0 if block.dt in (0, None) else block.dt)


def switching_law(K, *, law="sign", phi=0.05, Kv=0.0, input="S", name="switching", dt=0):
    """Switching-term block: input ``S``, output ``tau_sw = K psi(S) + Kv S``.

    Parameters
    ----------
    K : float or array_like of 3
        Switching gain per axis (N m), ``>= 0``; it must exceed the bound of
        the model error and disturbance for a sliding mode to exist.
    law : {"sign", "sat", "tanh"}
        ``psi``: the discontinuous sign (chatters), the boundary-layer
        saturation ``sat(S/phi)`` or the smooth ``tanh(S/phi)``.
    phi : float or array_like of 3
        Boundary-layer width (rad/s), ``> 0`` (unused by ``"sign"``).
    Kv : float or array_like of 3
        Linear term gain (N m s/rad), ``>= 0``: the paper's modified PD.
    input : str
        Surface signal it acts on: ``"S"`` (measured error rate) or ``"S_f"``
        (the surface on the filtered derivative).
    name : str
        Block name (``"switching"``, so it replaces the switching block of a preset).
    dt : float
        Sample time (s); 0 for continuous time.

    Examples
    --------
    >>> blk = switching_law(2.0, law="sat", phi=0.5, Kv=1.0)
    >>> blk.output(0, [], [0.25, -1.0, 0.0]).tolist()
    [1.25, -3.0, 0.0]
    """
    if law not in LAWS:
        raise ValueError(f"law must be one of {LAWS}, got {law!r}")
    kern = SwitchingKernel(law, K, phi, Kv)
    return make_block(kern, inputs=[check_signal_name(input, "input")], outputs=["tau_sw"], name=name, dt=dt)


def modified_pd_switching(K=None, Kv=None, *, law="sign", phi=0.05, input="S_f", name="switching", dt=0, Ks=None):
    """The paper's modified-PD switching law ``K psi(S_f) + Kv S_f`` (eq. (35) as corrected).

    Parameters
    ----------
    K : float or array_like of 3
        Switching gain (N m), ``>= 0`` (``Ks``, its old name, still works with a
        DeprecationWarning).
    Kv : float or array_like of 3
        Linear gain on the surface (N m s/rad), ``>= 0``.
    law : {"sign", "sat", "tanh"}
        ``psi``: sign (the paper), boundary-layer ``sat(S/phi)`` or ``tanh(S/phi)``.
    phi : float or array_like of 3
        Boundary-layer width (rad/s), ``> 0`` (unused by ``"sign"``).
    input : str
        The surface it acts on; default ``"S_f"``, the surface on the filtered
        derivative ``s/(tau_f s + 1) e`` of eqs. (36)-(37) (see
        :func:`~spherectl.controllers.filtered_derivative` and
        :func:`~spherectl.controllers.sliding_surface` with ``edot="edot_f"``).
    name : str
        Block name (``"switching"``, so it replaces the switching block of a preset).
    dt : float
        Sample time (s); 0 for continuous time.
    Ks : float or array_like of 3, optional
        Deprecated name of ``K``.

    Examples
    --------
    >>> blk = modified_pd_switching(0.001, 0.05, law="sat", phi=0.1)
    >>> blk.input_labels[0], blk.output(0, [], [0.05, 0.0, -1.0]).round(6).tolist()
    ('S_f[0]', [0.003, 0.0, -0.051])
    """
    if Ks is not None:
        import warnings

        if K is not None:
            raise TypeError("give K (or its deprecated name Ks), not both")
        warnings.warn("modified_pd_switching(Ks=...) is deprecated; use K=...", DeprecationWarning, stacklevel=2)
        K = Ks
    if K is None or Kv is None:
        raise TypeError("modified_pd_switching needs K and Kv")
    return switching_law(K, law=law, phi=phi, Kv=Kv, input=input, name=name, dt=dt)
