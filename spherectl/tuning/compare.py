"""The report's comparison: every preset with its old default and its tuned gains, train and held-out.

:func:`compare` evaluates, per preset, the hand-set default gains
(:data:`spherectl.controllers.presets.HAND_GAINS`) and the tuned gains on the
training set and on every held-out set (:func:`~spherectl.tuning.heldout_sets`),
and returns one :class:`~spherectl.Table` row per preset and variant
(``"default"`` / ``"tuned"``). :func:`pareto_figure` plots held-out RMS error
against torque total variation.

Columns: ``preset``, ``variant``, ``gains`` (JSON), then for ``train`` and
``heldout`` (all held-out scenarios pooled): ``*_rms_deg`` (mean RMS of the
error-vector norm, deg), ``*_tv`` (mean torque total-variation rate summed
over axes, N m/s), ``*_hf`` (mean over scenarios of the largest per-axis HF
power fraction of the torque above 20 Hz), ``*_failed`` (failed runs) and
``*_objective`` (the tuning objective); ``rms_deg.<set>`` per held-out set.
"""
from __future__ import annotations

import json

import numpy as np

from ..sim.studies import Table
from .objective import TrackingObjective
from .scenarios import as_sets, evaluate_sets, heldout_sets, pool_metrics, training_sets

__all__ = ["compare", "pareto_figure", "heldout_verdicts", "comparison_markdown"]


def _summary(metrics, objective):
    rms, tv = objective.terms(metrics)
    with np.errstate(invalid="ignore"):
        hf = np.asarray(metrics["tau_hf"], float).max(axis=-1).mean(axis=1)
    return {"rms_deg": rms, "tv": tv, "hf": hf, "failed": (~metrics["ok"]).sum(axis=1),
            "objective": np.asarray(objective(metrics), float)}


def compare(gains=None, presets=None, *, train=None, heldout=None, objective=None, client=None):
    """Comparison table of old-default vs tuned gains, on the training and held-out sets.

    Parameters
    ----------
    gains : dict, optional
        ``{preset: {gain: value}}`` tuned gains, or a tuned-gains document
        (``{"presets": {preset: {"gains": ...}}}``); default: the shipped
        file (:func:`spherectl.data.load_tuned_gains`), provisional entries included.
    presets : sequence of str, optional
        Presets to compare (default: those in ``gains``).
    train, heldout
        Training :class:`EvalSet` (or ``{name: EvalSet}``, pooled) and
        ``{name: EvalSet}`` held-out sets (defaults :func:`training_sets`,
        :func:`heldout_sets`).
    objective : TrackingObjective, optional
    client : distributed.Client, optional

    Returns
    -------
    Table
        Two rows per preset (``variant`` ``"default"`` then ``"tuned"``); see the module docstring.
    """
    from ..controllers.presets import HAND_GAINS
    from ..data import load_tuned_gains

    if gains is None:
        gains = load_tuned_gains()
    status = {}
    if "presets" in gains:
        status = {p: e.get("status", "") for p, e in gains["presets"].items()}
        gains = {p: e["gains"] for p, e in gains["presets"].items()}
    presets = list(gains) if presets is None else list(presets)
    missing = [p for p in presets if p not in gains]
    if missing:
        raise ValueError(f"no tuned gains for preset(s) {missing}; have {sorted(gains)}")
    train = as_sets(training_sets() if train is None else train)
    heldout = heldout_sets() if heldout is None else dict(heldout)
    clash = set(train) & set(heldout)
    if clash:
        raise ValueError(f"training and held-out sets must have different names, both have {sorted(clash)}")
    objective = TrackingObjective() if objective is None else objective
    cols = {k: [] for k in ("preset", "variant", "status", "gains")}
    num = {}
    for p in presets:
        variants = [("default", dict(HAND_GAINS[p])), ("tuned", {**HAND_GAINS[p], **gains[p]})]
        cands = [g for _, g in variants]
        got = evaluate_sets(p, cands, {**train, **heldout}, client=client, hf=True)
        per = {"train": pool_metrics(got[k] for k in train)}
        held = {k: got[k] for k in heldout}
        per["heldout"] = pool_metrics(held.values())
        for i, (v, g) in enumerate(variants):
            cols["preset"].append(p)
            cols["variant"].append(v)
            cols["status"].append(status.get(p, "") if v == "tuned" else "hand-set")
            shown = {k: g[k] for k in gains[p] if k in g}  # the tuned gains, at their default or tuned value
            cols["gains"].append(json.dumps(shown, sort_keys=True))
            for part, m in per.items():
                for k, arr in _summary(m, objective).items():
                    num.setdefault(f"{part}_{k}", []).append(arr[i])
            for name, m in held.items():
                num.setdefault(f"rms_deg.{name}", []).append(objective.terms(m)[0][i])
    table = {k: np.asarray(v, dtype=str) for k, v in cols.items()}
    table.update({k: np.asarray(v, dtype=int if k.endswith("_failed") else float) for k, v in num.items()})
    return Table(table)


def heldout_verdicts(table):
    """``{preset: (default_objective, tuned_objective, tuned <= default)}`` on the held-out set."""
    out = {}
    rows = table.rows()
    for p in dict.fromkeys(r["preset"] for r in rows):
        d = next(r for r in rows if r["preset"] == p and r["variant"] == "default")["heldout_objective"]
        t = next(r for r in rows if r["preset"] == p and r["variant"] == "tuned")["heldout_objective"]
        out[p] = (d, t, bool(t <= d))
    return out


def comparison_markdown(table):
    """The comparison table as a Markdown table (for report.md), plus the held-out verdict per preset.

    Examples
    --------
    >>> from spherectl import Table
    >>> t = Table({"preset": ["sta", "sta"], "variant": ["default", "tuned"], "gains": ['{"k1": 0.01}', '{"k1": 0.02}'],
    ...            "train_rms_deg": [0.002, 0.001], "heldout_rms_deg": [0.003, 0.001], "heldout_tv": [0.2, 0.3],
    ...            "heldout_hf": [0.3, 0.3], "heldout_failed": [0, 0], "train_objective": [0.004, 0.003],
    ...            "heldout_objective": [0.005, 0.004]})
    >>> print(comparison_markdown(t).splitlines()[2])
    | sta | default | k1=0.01 | 0.002 | 0.003 | 0.2 | 0.3 | 0 | 0.004 | 0.005 |
    """
    cols = [("preset", "preset"), ("variant", "variant"), ("gains", "gains"), ("train_rms_deg", "train RMS (deg)"),
            ("heldout_rms_deg", "held-out RMS (deg)"), ("heldout_tv", "held-out torque TV (N m/s)"),
            ("heldout_hf", "held-out HF fraction"), ("heldout_failed", "held-out failures"),
            ("train_objective", "train objective"), ("heldout_objective", "held-out objective")]
    lines = ["| " + " | ".join(h for _, h in cols) + " |", "|" + "---|" * len(cols)]
    for r in table.rows():
        cells = []
        for k, _ in cols:
            v = r[k]
            if k == "gains":
                cells.append(", ".join(f"{g}={x:.3g}" for g, x in json.loads(v).items()))
            elif isinstance(v, float):
                cells.append(f"{v:.4g}")
            else:
                cells.append(str(v))
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    for p, (d, t, ok) in heldout_verdicts(table).items():
        lines.append(f"- {p}: held-out objective {d:.4g} (default) -> {t:.4g} (tuned): "
                     + ("no worse" if ok else "WORSE than the default"))
    return "\n".join(lines)


def pareto_figure(table, *, part="heldout", ax=None):
    """Scatter of RMS error against torque total variation (log-log), default vs tuned, per preset.

    The tuned points on the Pareto front (no other tuned point has both lower
    RMS error and lower TV) are joined by a line.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=(6.4, 4.6))
    else:
        fig = ax.figure
    rms, tv = np.asarray(table[f"{part}_rms_deg"]), np.asarray(table[f"{part}_tv"])
    presets, variants = np.asarray(table["preset"]), np.asarray(table["variant"])
    colors = {p: f"C{i}" for i, p in enumerate(dict.fromkeys(presets))}
    for i in range(len(rms)):
        if not (np.isfinite(rms[i]) and np.isfinite(tv[i])):
            continue
        tuned = variants[i] == "tuned"
        ax.scatter(tv[i], rms[i], color=colors[presets[i]], marker="o" if tuned else "x", s=40 if tuned else 30,
                   label=presets[i] if tuned else None, zorder=3)
        if tuned:
            ax.annotate(presets[i], (tv[i], rms[i]), textcoords="offset points", xytext=(4, 3), fontsize=8)
    t = np.flatnonzero((variants == "tuned") & np.isfinite(rms) & np.isfinite(tv))
    front = [i for i in t if not any((tv[j] <= tv[i]) and (rms[j] <= rms[i]) and (tv[j] < tv[i] or rms[j] < rms[i])
                                     for j in t)]
    front = sorted(front, key=lambda i: tv[i])
    if len(front) > 1:
        ax.plot(tv[front], rms[front], "k--", lw=0.8, zorder=2, label="Pareto front (tuned)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("torque total variation rate, summed over axes (N m/s)")
    ax.set_ylabel("RMS tracking error (deg)")
    ax.set_title(f"{part}: tuned (o) vs hand-set default (x)")
    ax.legend(fontsize=7, loc="best")
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return fig
