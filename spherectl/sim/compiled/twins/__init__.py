"""Built-in numba twins of spherectl's block kernels (imported for their registrations).

Modules: :mod:`.plant` (sampled RK4 rotor), :mod:`.signals` (references, noise,
disturbances), :mod:`.control` (error, derivative filter, surface, inverse
dynamics, switching laws, adaptive switching, PID, junctions),
:mod:`.fuzzy` (fuzzy equivalent over the exact Mamdani kernel or a lookup
table), :mod:`.lti` (``control.StateSpace`` blocks).
"""
from . import control, fuzzy, lti, plant, signals  # noqa: F401
from . import adaptive_fuzzy  # noqa: F401  (issue 16 twin: adaptive fuzzy equivalent)
from . import actuator  # noqa: F401  (issue 13: coil torque model and current allocator)
from . import hardware  # noqa: F401  (issue 21: sensor, estimators, delay, coil drive)
