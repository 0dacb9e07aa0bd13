"""Transport delay of whole samples between the controller and the actuator."""
from __future__ import annotations

import dataclasses

import numpy as np

from .._validation import check_count, check_dt
from ..blocks import Kernel, make_block, param

__all__ = ["DelayKernel", "transport_delay"]


@dataclasses.dataclass(frozen=True)
class DelayKernel(Kernel):
    """``y_k = u_{k - samples}`` per channel (``width`` channels); states ``(u_{k-1}, ..., u_{k-samples})``.

    The buffer starts at zero: before ``t = 0`` the command was 0 (the
    amplifier was off), so the first ``samples`` outputs are 0.
    """
    twin = "spherectl.hardware._twin:TWIN_DELAY"  # hand twin, loaded lazily

    samples: int = param(structural=True, default=1, doc="delay (samples)")
    width: int = param(structural=True, default=3, doc="channels")

    @property
    def nstates(self):
        return self.samples * self.width

    @property
    def feedthrough(self):
        return self.samples == 0

    def output(self, t, x, u):
        if self.samples == 0:
            return np.array(u, dtype=float)
        x = np.asarray(x, dtype=float)
        return x[..., self.width * (self.samples - 1):].copy()

    def update(self, t, x, u):
        x = np.asarray(x, dtype=float)
        if self.samples == 0:
            return np.zeros(x.shape)
        u = np.asarray(u, dtype=float)
        shape = np.broadcast_shapes(x.shape[:-1], u.shape[:-1])
        return np.concatenate([np.broadcast_to(u, shape + (self.width,)),
                               np.broadcast_to(x[..., :-self.width], shape + (x.shape[-1] - self.width,))], -1)


def transport_delay(samples=1, *, dt, inputs="tau_cmd", outputs="tau_delayed", width=3, name="delay"):
    """Delay of ``samples`` whole samples: ``y[k] = u[k - samples]`` (zero before the start).

    Parameters
    ----------
    samples : int
        Delay in samples (>= 0; default 1, the usual one-sample computation delay).
    dt : float
        Sample time (> 0, keyword).
    inputs, outputs : str
        Signal base names (default ``tau_cmd`` in, ``tau_delayed`` out).
    width : int
        Channels (default 3).
    name : str

    Examples
    --------
    >>> import numpy as np
    >>> d = transport_delay(2, dt=1e-3)
    >>> k, x = d.kernel, np.zeros(6)
    >>> out = []
    >>> for j in range(4):
    ...     u = np.full(3, j + 1.0)
    ...     out.append(float(k.output(0.0, x, u)[0])); x = k.update(0.0, x, u)
    >>> out
    [0.0, 0.0, 1.0, 2.0]
    """
    n = check_count(samples, "samples", minimum=0)
    w = check_count(width, "width")
    dt = check_dt(dt)
    if not dt:
        raise ValueError("transport_delay needs a sample time dt > 0 (a delay of whole samples)")
    from ..blocks import signal_names

    states = [f"u{j + 1}[{i}]" for j in range(n) for i in range(w)] or None
    return make_block(DelayKernel(samples=n, width=w), inputs=signal_names(inputs, w), outputs=signal_names(outputs, w),
                      states=states, name=name, dt=dt)
