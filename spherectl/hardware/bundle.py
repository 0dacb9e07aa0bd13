"""The realistic hardware bundle and the relabelling that wires it into a loop."""
from __future__ import annotations

import dataclasses
import math

import control

from ..blocks import KernelSystem

__all__ = ["Hardware", "realistic", "measured_block", "REALISTIC"]

#: The documented defaults of :func:`realistic` (assumptions for a small PM spherical motor on a bench).
REALISTIC = {
    # a 14-bit absolute reading per axis over one turn (e.g. a magnetic/optical 14-bit encoder or a
    # Hall-sensor orientation estimate of that resolution): step 2 pi / 2**14 = 0.38 mrad (0.022 deg)
    "bits": 14,
    # read-out noise before the converter, std (rad): 0.1 mrad (0.006 deg), below one count
    "noise": 1e-4,
    # the reading is taken at the sample (no extra latency) ...
    "latency": 0,
    # ... but the command reaches the amplifiers one sample later (computation + PWM update)
    "delay": 1,
    # velocity from positions: the steady-state Kalman filter, acceleration density 3 rad/s^2/sqrt(Hz)
    # (a design choice: the smallest summed RMS of proposed, smc-bl and smc on the nominal circle among
    # 1, 3, 10, 30, 200; higher densities pass more quantisation noise into qdot_est)
    "estimator": "kalman",
    "accel_noise": 3.0,
    # coil drive: spherectl.hardware.DRIVE_DEFAULTS (R 4 ohm, L 2 mH, 24 V, 2 A, PI on 10 substeps)
    "drive": True,
    "sensor_seed": 7,
}


@dataclasses.dataclass(frozen=True)
class Hardware:
    """Hardware blocks for :func:`spherectl.closed_loop` (any may be None); ``closed_loop(..., **hw)`` works.

    Attributes
    ----------
    sensor, estimator, delay, drive : KernelSystem or None
    """

    sensor: object = None
    estimator: object = None
    delay: object = None
    drive: object = None

    def keys(self):
        return ("sensor", "estimator", "delay", "drive")

    def __getitem__(self, key):
        if key not in self.keys():
            raise KeyError(key)
        return getattr(self, key)

    def replace(self, **changes):
        """Copy with some blocks replaced (None removes one)."""
        return dataclasses.replace(self, **changes)


def realistic(dt, *, bits=None, noise=None, latency=None, delay=None, estimator=None, drive=None, seed=None,
              **estimator_options):
    """The documented realistic bundle (:data:`REALISTIC`) as :class:`Hardware`, with optional overrides.

    Parameters
    ----------
    dt : float
        Loop sample time (s).
    bits, noise, latency : optional
        Sensor resolution (bits over one turn), noise std (rad), latency (samples).
    delay : int, optional
        Transport delay (samples); 0 removes the delay block.
    estimator : {"difference", "levant", "kalman"}, optional
    drive : bool, optional
        False: no coil drive (the loop keeps its ideal actuator).
    seed : int, optional
        Sensor noise seed.
    **estimator_options
        Passed to :func:`~spherectl.hardware.velocity_estimator` (``tau_f``, ``L``, ``accel_noise``, ...).

    Examples
    --------
    >>> import spherectl as sc
    >>> dt = 1e-3
    >>> hw = sc.hardware.realistic(dt)
    >>> loop = sc.closed_loop(sc.spherical_motor(dt=dt), sc.references.circle(0.35, 4.0, dt=dt),
    ...                       sc.controller("smc-bl", dt=dt), **hw)
    >>> [s.name for s in loop.syslist]
    ['reference', 'sensor', 'estimator', 'error', 'surface', 'equivalent', 'switching', 'sum', 'delay', 'drive', 'motor']
    """
    from .delay import transport_delay
    from .drive import coil_drive
    from .estimators import velocity_estimator
    from .sensor import resolution_from_bits, sensor

    d = REALISTIC
    bits = d["bits"] if bits is None else bits
    noise = d["noise"] if noise is None else noise
    latency = d["latency"] if latency is None else latency
    delay = d["delay"] if delay is None else delay
    kind = d["estimator"] if estimator is None else estimator
    drive = d["drive"] if drive is None else drive
    seed = d["sensor_seed"] if seed is None else seed
    sen = sensor(bits=bits, noise=noise, latency=latency, seed=seed, dt=dt)
    opts = dict(estimator_options)
    if kind == "kalman":
        opts.setdefault("accel_noise", d["accel_noise"])
        res = resolution_from_bits(bits)
        opts.setdefault("meas_noise", max(math.sqrt(float(noise) ** 2 + res ** 2 / 12.0), 1e-6))
    est = velocity_estimator(kind, dt=dt, **opts)
    dly = transport_delay(delay, dt=dt) if delay else None
    drv = coil_drive(dt=dt) if drive else None
    return Hardware(sensor=sen, estimator=est, delay=dly, drive=drv)


def measured_block(block, mapping):
    """A copy of ``block`` with its input (and output) signal base names renamed by ``mapping``.

    ``measured_block(blk, {"q": "q_meas", "qdot": "qdot_est"})`` makes a
    controller block read the sensor and the estimator. Kernel, name, states
    and sample time are kept; ``block`` is unchanged.

    Raises
    ------
    TypeError
        For a block that is neither a spherectl :class:`~spherectl.blocks.KernelSystem`
        nor a ``control.StateSpace``.

    Examples
    --------
    >>> from spherectl.controllers import tracking_error
    >>> measured_block(tracking_error(dt=1e-3), {"q": "q_meas"}).input_labels[6:]
    ['q_meas[0]', 'q_meas[1]', 'q_meas[2]', 'qdot[0]', 'qdot[1]', 'qdot[2]']
    """
    def rename(labels):
        out = []
        for lab in labels:
            base, br, rest = lab.partition("[")
            out.append(mapping.get(base, base) + br + rest)
        return out

    ins, outs = rename(block.input_labels), rename(block.output_labels)
    if ins == list(block.input_labels) and outs == list(block.output_labels):
        return block
    if isinstance(block, KernelSystem):
        return KernelSystem(block.kernel, inputs=ins, outputs=outs, states=list(block.state_labels) or None,
                            name=block.name, dt=block.dt)
    if isinstance(block, control.StateSpace):
        return control.ss(block.A, block.B, block.C, block.D, inputs=ins, outputs=outs,
                          states=list(block.state_labels) or None, name=block.name, dt=block.dt)
    raise TypeError(f"cannot rewire block {block.name!r} of type {type(block).__name__} to measured signals; "
                    "build it with the signal names you need")


