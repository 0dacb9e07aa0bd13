"""Layout of one row's streaming-metric state (a leaf module: :mod:`.metrics_stream` and the numba
:mod:`.metrics_kernels` both read it, and neither imports the other for it)."""

__all__ = ["ROW_FIELDS", "ROW_SCALARS"]

#: Per-axis accumulators of one row, in state order (field ``i`` at columns ``i*C .. i*C + C``).
ROW_FIELDS = ("abs_e", "sq_e", "tabs_e", "sq_tau", "tv", "max_e", "max_tau",
              "p_ae", "p_e2", "p_te", "p_tau2", "p_tau", "shift", "s1", "s2")
#: Scalar accumulators of one row, after the fields.
ROW_SCALARS = ("sq_e_tot", "p_ne2", "max_e_tot", "has_prev", "has_shift")
