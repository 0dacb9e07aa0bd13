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
``*_objective`` (the tuning objective); per held-out set ``rms_deg.<set>``
(mean), ``worst_rms_deg.<set>``, ``worst_max_deg.<set>`` (largest
``max ||e||`` over the metric window) and ``lost.<set>`` (runs that lost the
reference, :func:`~spherectl.tuning.lost_reference`). :func:`family_table`
groups those by reference family, :func:`family_figure` plots them, and
:func:`shares_table` measures the fuzzy part's share of the needed torque on
the clean held-out runs.
"""
from __future__ import annotations

import json

import numpy as np

from ..sim.studies import Table
from .objective import TrackingObjective, lost_reference
from .scenarios import as_sets, evaluate_sets, pool_metrics

__all__ = ["compare", "pareto_figure", "heldout_verdicts", "comparison_markdown", "family_table", "family_markdown",
           "family_figure", "torque_shares_on", "shares_table", "shares_markdown"]


def _summary(metrics, objective):
    rms, tv = objective.terms(metrics)
    with np.errstate(invalid="ignore"):
        hf = np.asarray(metrics["tau_hf"], float).max(axis=-1).mean(axis=1)
    return {"rms_deg": rms, "tv": tv, "hf": hf, "failed": (~metrics["ok"]).sum(axis=1),
            "objective": np.asarray(objective(metrics), float)}


def compare(gains=None, presets=None, *, train=None, heldout=None, objective=None, client=None,
            variants=("default", "tuned")):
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
        ``{name: EvalSet}`` held-out sets (defaults
        :func:`~spherectl.tuning.family_training_sets`,
        :func:`~spherectl.tuning.family_heldout_sets`).
    objective : TrackingObjective, optional
    client : distributed.Client, optional
    variants : tuple of str
        Which rows to compute: ``"default"`` (hand-set gains) and/or ``"tuned"``.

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
    from .families import family_heldout_sets, family_training_sets

    train = as_sets(family_training_sets() if train is None else train)
    heldout = family_heldout_sets() if heldout is None else dict(heldout)
    clash = set(train) & set(heldout)
    if clash:
        raise ValueError(f"training and held-out sets must have different names, both have {sorted(clash)}")
    objective = TrackingObjective() if objective is None else objective
    cols = {k: [] for k in ("preset", "variant", "status", "gains")}
    num = {}
    for p in presets:
        rows_ = [("default", dict(HAND_GAINS[p])), ("tuned", {**HAND_GAINS[p], **gains[p]})]
        rows_ = [(v, g) for v, g in rows_ if v in variants]
        cands = [g for _, g in rows_]
        got = evaluate_sets(p, cands, {**train, **heldout}, client=client, hf=True)
        per = {"train": pool_metrics(got[k] for k in train)}
        held = {k: got[k] for k in heldout}
        per["heldout"] = pool_metrics(held.values())
        for i, (v, g) in enumerate(rows_):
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
                with np.errstate(invalid="ignore"):
                    rms_s = np.degrees(np.asarray(m["e_rms_total"], float)[i])
                    max_s = np.degrees(np.asarray(m["e_max_total"], float)[i])
                num.setdefault(f"worst_rms_deg.{name}", []).append(float(np.nanmax(rms_s)) if np.isfinite(rms_s).any()
                                                                  else float("inf"))
                num.setdefault(f"worst_max_deg.{name}", []).append(float(np.nanmax(max_s)) if np.isfinite(max_s).any()
                                                                  else float("inf"))
                num.setdefault(f"lost.{name}", []).append(int(lost_reference({k: v[i:i + 1] for k, v in m.items()}).sum()))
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


def torque_shares_on(preset, gains, sets, *, t_start=None):
    """The fuzzy (equivalent) part's share of the needed torque, per scenario of every set.

    Each set runs as one batch with full trajectories; the needed torque is
    the true plant's inverse dynamics along the trajectory it actually moved
    (:func:`spherectl.analysis.torque_share.needed_torque`), and
    ``share = RMS(tau_eq) / RMS(needed)``, ``mismatch = RMS(tau_eq - needed) /
    RMS(needed)`` over the metric window (:func:`~spherectl.analysis.torque_share.share_of`).

    Returns
    -------
    dict
        ``{set name: {"share": (n,), "mismatch": (n,), "ok": (n,) bool}}``.
    """
    from ..analysis.torque_share import needed_torque, share_of
    from ..motor.params import ParamBatch
    from ..motor import MotorParams
    from ..sim.batch import run_batch
    from .scenarios import _stacked_loops, _x0_motor

    out = {}
    for name, sset in dict(sets).items():
        loop, scen = _stacked_loops(preset, [dict(gains)], [sset])
        n = len(sset)
        pb = MotorParams.stack(list(sset.params))
        scen = dict(scen)
        scen["motor.params"] = ParamBatch(*(np.asarray(f) for f in pb))
        if sset.noise_power is not None:
            scen["disturbance.seed"] = np.asarray(sset.seeds, np.uint64)
        if any(sset.initial_offset_deg) or sset.from_rest:
            scen["x0.motor"] = _x0_motor(sset)
        res = run_batch(loop, sset.T, scen, keep=True, metrics=False, progress=False)
        q, qd, teq = res.signal("q"), res.signal("qdot"), res.signal("tau_eq")
        sh, mm = np.full(n, np.nan), np.full(n, np.nan)
        for i, p in enumerate(sset.params):
            if res.status[i] != "ok":
                continue
            need = needed_torque(res.time, q[i], qd[i], p)
            sh[i], mm[i] = share_of(res.time[:-1], teq[i][:-1], need, sset.t_start if t_start is None else t_start)
        out[name] = {"share": sh, "mismatch": mm, "ok": res.ok.copy()}
    return out


def _family_of(set_name, families):
    hits = [f for f in families if set_name.startswith(f + "-") or set_name == f]
    return max(hits, key=len) if hits else set_name


def family_table(table, *, variant="tuned", families=None):
    """The held-out comparison grouped by reference family: one row per preset and family.

    Columns ``preset``, ``family``, ``mean_rms_deg`` (mean over the family's
    sets of their mean RMS), ``worst_rms_deg``, ``worst_max_deg`` and
    ``lost`` (runs that lost the reference) from a :func:`compare` table.
    """
    from .families import HELDOUT_FAMILIES

    families = HELDOUT_FAMILIES if families is None else tuple(families)
    sets = [k[len("rms_deg."):] for k in table.names if k.startswith("rms_deg.")]
    cols = {k: [] for k in ("preset", "family", "mean_rms_deg", "worst_rms_deg", "worst_max_deg", "lost")}
    for r in table.rows():
        if r["variant"] != variant:
            continue
        by = {}
        for s_ in sets:
            by.setdefault(_family_of(s_, families), []).append(s_)
        for fam, names in by.items():
            cols["preset"].append(r["preset"])
            cols["family"].append(fam)
            cols["mean_rms_deg"].append(float(np.mean([r[f"rms_deg.{n}"] for n in names])))
            cols["worst_rms_deg"].append(float(np.max([r[f"worst_rms_deg.{n}"] for n in names])))
            cols["worst_max_deg"].append(float(np.max([r[f"worst_max_deg.{n}"] for n in names])))
            cols["lost"].append(int(np.sum([r[f"lost.{n}"] for n in names])))
    out = {k: np.asarray(v, dtype=str) for k, v in cols.items() if k in ("preset", "family")}
    out.update({k: np.asarray(v, dtype=int if k == "lost" else float) for k, v in cols.items()
                if k not in ("preset", "family")})
    return Table(out)


def family_markdown(ft):
    """:func:`family_table` as a Markdown table: mean / worst RMS (deg) per preset (rows) and family (columns).

    Examples
    --------
    >>> from spherectl import Table
    >>> ft = Table({"preset": ["sta", "sta"], "family": ["a", "b"], "mean_rms_deg": [0.001, 0.002],
    ...             "worst_rms_deg": [0.003, 0.004], "worst_max_deg": [0.01, 0.02], "lost": [0, 1]})
    >>> print(family_markdown(ft).splitlines()[2])
    | sta | 0.001 / 0.003 | 0.002 / 0.004 | 0.02 | 1 |
    """
    presets = list(dict.fromkeys(ft["preset"]))
    fams = list(dict.fromkeys(ft["family"]))
    rows = ft.rows()
    head = "| preset | " + " | ".join(f"{f}: mean / worst RMS (deg)" for f in fams) + " | worst max error (deg) | lost |"
    lines = [head, "|" + "---|" * (len(fams) + 3)]
    for p in presets:
        rs = {r["family"]: r for r in rows if r["preset"] == p}
        cells = [f"{rs[f]['mean_rms_deg']:.3g} / {rs[f]['worst_rms_deg']:.3g}" for f in fams]
        worst = max(rs[f]["worst_max_deg"] for f in fams)
        lost = sum(rs[f]["lost"] for f in fams)
        lines.append(f"| {p} | " + " | ".join(cells) + f" | {worst:.3g} | {lost} |")
    return "\n".join(lines)


def family_figure(ft, ax=None):
    """Bar chart of the held-out RMS error by reference family and preset (mean bars, worst case as markers).

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=(7.5, 4.2))
    else:
        fig = ax.figure
    presets = list(dict.fromkeys(ft["preset"]))
    fams = list(dict.fromkeys(ft["family"]))
    rows = ft.rows()
    w = 0.8 / max(1, len(fams))
    x = np.arange(len(presets))
    for k, f in enumerate(fams):
        mean = [next(r["mean_rms_deg"] for r in rows if r["preset"] == p and r["family"] == f) for p in presets]
        worst = [next(r["worst_rms_deg"] for r in rows if r["preset"] == p and r["family"] == f) for p in presets]
        ax.bar(x + (k - (len(fams) - 1) / 2) * w, mean, w, label=f"{f} (mean)", color=f"C{k}", alpha=0.8)
        ax.plot(x + (k - (len(fams) - 1) / 2) * w, worst, "v", color=f"C{k}", markersize=5,
                label=f"{f} (worst)")
    ax.set_yscale("log")
    ax.set_xticks(x)
    ax.set_xticklabels(presets, rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("held-out RMS tracking error (deg)")
    ax.set_title("held-out reference families (never in training): mean and worst case")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(True, axis="y", which="both", alpha=0.3)
    fig.tight_layout()
    return fig


def shares_table(presets=None, gains=None, *, heldout=None):
    """The fuzzy part's share of the needed torque on the *clean* held-out runs, by preset and family.

    Columns ``preset``, ``family``, ``n`` (runs), ``share_min``, ``share_mean``,
    ``share_max``, ``mismatch_mean``, ``mismatch_max`` (see :func:`torque_shares_on`).
    ``presets`` defaults to the fuzzy presets, ``gains`` to the shipped defaults.
    """
    from ..controllers import DEFAULT_GAINS
    from .families import family_heldout_sets
    from .space import FUZZY_PRESETS

    presets = list(FUZZY_PRESETS if presets is None else presets)
    held = family_heldout_sets(noise=(False,)) if heldout is None else dict(heldout)
    held = {k: v for k, v in held.items() if v.noise_power is None}
    cols = {k: [] for k in ("preset", "family", "n", "share_min", "share_mean", "share_max", "mismatch_mean",
                            "mismatch_max")}
    for p in presets:
        g = dict(DEFAULT_GAINS[p]) if gains is None else {**DEFAULT_GAINS[p], **gains.get(p, {})}
        g = {k: v for k, v in g.items() if v is not None}
        got = torque_shares_on(p, g, held)
        by = {}
        for name, v in got.items():
            by.setdefault(held[name].family, []).append(v)
        for fam, parts in by.items():
            sh = np.concatenate([v["share"] for v in parts])
            mm = np.concatenate([v["mismatch"] for v in parts])
            cols["preset"].append(p)
            cols["family"].append(fam)
            cols["n"].append(int(sh.size))
            for k, f in (("share_min", np.min), ("share_mean", np.mean), ("share_max", np.max)):
                cols[k].append(float(f(sh)) if np.isfinite(sh).all() else float("nan"))
            cols["mismatch_mean"].append(float(np.mean(mm)) if np.isfinite(mm).all() else float("nan"))
            cols["mismatch_max"].append(float(np.max(mm)) if np.isfinite(mm).all() else float("nan"))
    out = {k: np.asarray(v, dtype=str) for k, v in cols.items() if k in ("preset", "family")}
    out.update({k: np.asarray(v, dtype=int if k == "n" else float) for k, v in cols.items()
                if k not in ("preset", "family")})
    return Table(out)


def shares_markdown(st):
    """:func:`shares_table` as Markdown."""
    lines = ["| preset | family | runs | share min / mean / max | mismatch mean / max |", "|---|---|---|---|---|"]
    for r in st.rows():
        lines.append(f"| {r['preset']} | {r['family']} | {r['n']} | {r['share_min']:.3f} / {r['share_mean']:.3f} / "
                     f"{r['share_max']:.3f} | {r['mismatch_mean']:.3f} / {r['mismatch_max']:.3f} |")
    return "\n".join(lines)
