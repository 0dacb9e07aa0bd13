"""Regenerate ``docs/shaft_path_3d.png`` (README's first figure): ``python docs/shaft_path_3d.py``.

The adaptive proposed controller (proposed-adaptive) on the 20 deg circle, plant inertia +30 %, 40 % noise,
starting 8 deg off the reference: the shaft tip spirals onto the circle.
"""
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from spherectl.experiments import Case, run  # noqa: E402
from spherectl.plotting import plot_shaft_path, scenario_title  # noqa: E402

sc = Case("readme", "proposed-adaptive", uncertainty=0.3, noise_fraction=0.4, initial_offset_deg=(8.0, -8.0, 0.0),
              T=8.0, t_start=4.0)
res = run(sc)
fig = plot_shaft_path(res.response, title="shaft tip on the sphere: proposed-adaptive controller, plant inertia +30 %,\n"
                                         "40 % noise, 20 deg circle, starting 8 deg off", elev=35, azim=-55)
out = Path(__file__).with_suffix(".png")
fig.savefig(out, dpi=110)
print(f"wrote {out} (RMS error over t >= 4 s: {res.metrics['rms_e_deg']:.3g} deg)")
