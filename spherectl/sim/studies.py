"""Studies over many scenarios: Monte Carlo and parameter sweeps, in-process or on Dask.

:func:`run_study` splits a scenario set (see :mod:`spherectl.sim.batch`)
into chunks of ``chunk_size`` scenarios, runs each chunk with
:func:`~spherectl.sim.batch.run_batch` (metrics only) and returns a tidy
:class:`Table`, one row per scenario. Without ``client``/``scheduler`` the
chunks run in this process; with a ``dask.distributed`` client (or a
scheduler address) they run as tasks on the cluster. Results do not depend
on where or how chunked they ran: scenario rows are independent and the noise
is counter-based, so a Dask study equals the local one bit for bit.

With ``out_dir`` every finished chunk is written atomically (a temporary file
in ``out_dir``, then ``os.replace``) to ``out_dir/chunk_XXXXX.npz``, with a
fingerprint of the loop itself (every block's parameters and the wiring, see
:func:`~spherectl.sim.fingerprint.loop_fingerprint`), the scenarios, the
horizon and the settings. A rerun loads finished chunks instead of
recomputing them (resume after an interruption); a chunk that cannot be read
(truncated, corrupted) or was computed for another loop or settings is
recomputed, with a :class:`StudyChunkWarning` naming the file and the reason.

:func:`monte_carlo` and :func:`sweep` build the scenario sets of the two
usual studies.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # annotations only (not imported at run time)
    from collections.abc import Mapping, Sequence
    from typing import Any
    
    import control

import csv
import hashlib
import os
import tempfile
import warnings

import numpy as np

from .._validation import check_count
from ..motor import _numba_plant
from ..motor.params import MotorParams, ParamBatch
from .batch import _normalise, _progress, run_batch, scenario_count, take_scenarios
from .fingerprint import loop_fingerprint

__all__ = ["Table", "run_study", "monte_carlo", "sweep", "scenario_columns", "StudyChunkWarning"]


class StudyChunkWarning(UserWarning):
    """A stored study chunk was not reused (unreadable, or computed for another loop/settings) and is recomputed."""


# ---------------------------------------------------------------- table

class Table:
    """A small column table: ``{name: 1-D numpy array}``, all of one length.

    ``(N, k)`` columns are split into ``name[0] .. name[k-1]``.

    Examples
    --------
    >>> t = Table({"a": [1, 2], "b": [[0.1, 0.2], [0.3, 0.4]]})
    >>> t.names
    ['a', 'b[0]', 'b[1]']
    >>> t.rows()[1]["b[0]"]
    0.3
    """

    def __init__(self, columns):
        cols = {}
        for name, v in dict(columns).items():
            a = np.asarray(v)
            if a.ndim == 1:
                cols[name] = a
            elif a.ndim == 2:
                for j in range(a.shape[1]):
                    cols[f"{name}[{j}]"] = a[:, j]
            else:
                raise ValueError(f"column {name!r} must be 1-D or 2-D, got shape {a.shape}")
        lens = {len(a) for a in cols.values()}
        if len(lens) > 1:
            raise ValueError(f"columns have different lengths: { {k: len(a) for k, a in cols.items()} }")
        self.columns = cols

    @property
    def names(self):
        return list(self.columns)

    def __len__(self):
        return len(next(iter(self.columns.values()))) if self.columns else 0

    def __getitem__(self, name):
        if name in self.columns:
            return self.columns[name]
        stacked = [k for k in self.columns if k.startswith(f"{name}[")]
        if stacked:
            return np.stack([self.columns[k] for k in stacked], -1)
        raise KeyError(f"no column {name!r}; columns are {self.names}")

    def __contains__(self, name):
        return name in self.columns

    def __eq__(self, other):
        if not isinstance(other, Table) or self.names != other.names:
            return False
        return all(np.array_equal(self.columns[k], other.columns[k], equal_nan=self.columns[k].dtype.kind == "f")
                   for k in self.names)

    def rows(self):
        """List of ``{column: python value}`` dicts, one per row."""
        names = self.names
        cols = [self.columns[k].tolist() for k in names]
        return [dict(zip(names, vals)) for vals in zip(*cols)]

    def to_csv(self, path):
        """Write a CSV file with a header row; returns ``path``."""
        with open(path, "w", newline="", encoding="utf-8") as f:
            w = csv.writer(f)
            w.writerow(self.names)
            cols = [self.columns[k] for k in self.names]
            for i in range(len(self)):
                w.writerow([repr(float(c[i])) if c.dtype.kind == "f" else c[i] for c in cols])
        return path

    def to_pandas(self):
        """A ``pandas.DataFrame`` (needs pandas)."""
        try:
            import pandas as pd
        except ImportError:  # pragma: no cover - optional
            raise ImportError("to_pandas() needs pandas; use rows() or to_csv() otherwise") from None
        return pd.DataFrame(self.columns)

    def select(self, mask):
        """Rows where ``mask`` is true (a new Table)."""
        mask = np.asarray(mask)
        return Table({k: v[mask] for k, v in self.columns.items()})

    def summary(self, names=None, *, ok_only=True, quantiles=(0.05, 0.5, 0.95)):
        """``{column: {"mean", "std", "min", "q05", "q50", "q95", "max", "n"}}`` over finished runs.

        Parameters
        ----------
        names : str or sequence of str, optional
            Numeric columns to summarise (default: every float column).

        Raises
        ------
        ValueError
            For a name that is not a numeric column (the message lists them).
        """
        t = self.select(self.columns["status"] == "ok") if ok_only and "status" in self.columns else self
        numeric = [k for k, v in t.columns.items() if v.dtype.kind in "fiu"]
        if isinstance(names, str):
            names = [names]
        for k in names or ():
            if k not in numeric:
                raise ValueError(f"names: {k!r} is not a numeric column of this table; numeric columns are {numeric}")
        out = {}
        for k in names or [k for k, v in t.columns.items() if v.dtype.kind == "f"]:
            v = t.columns[k].astype(float)
            v = v[np.isfinite(v)]
            if not v.size:
                out[k] = {"n": 0}
                continue
            d = {"n": int(v.size), "mean": float(v.mean()), "std": float(v.std()), "min": float(v.min()),
                 "max": float(v.max())}
            for q in quantiles:
                d[f"q{int(round(q * 100)):02d}"] = float(np.quantile(v, q))
            out[k] = d
        return out

    @staticmethod
    def concat(tables):
        tables = list(tables)
        names = tables[0].names
        return Table({k: np.concatenate([t.columns[k] for t in tables]) for k in names})

    def __repr__(self):
        return f"Table({len(self)} rows, columns={self.names})"

    def _repr_html_(self):  # Jupyter: first and last rows as an HTML table (spherectl._repr)
        from .._repr import table_html; return table_html(self)  # noqa: E702


def scenario_columns(scenarios):
    """Table columns describing a scenario set (parameters per scenario)."""
    cols = {}
    for key, v in _normalise(scenarios).items():
        if isinstance(v, ParamBatch):
            prefix = key.split(".")[0]
            for f in ParamBatch._fields:
                a = np.asarray(getattr(v, f))
                if a.ndim == 2 and np.all(a == a[:, :1]):
                    a = a[:, 0]
                cols[f"{prefix}.{f}"] = a
        else:
            a = np.asarray(v)
            if a.ndim == 2 and key not in ("x0",) and not key.startswith("x0.") and np.all(a == a[:, :1]):
                a = a[:, 0]
            if a.ndim <= 2:
                cols[key] = a
    return cols


# ---------------------------------------------------------------- chunk runner

_LOOPS = {}  # sha256 of pickled loop bytes -> loop (a Dask worker unpickles a study's loop once, not per chunk)


def _unpickled(payload):
    key = hashlib.sha256(payload).hexdigest()
    loop = _LOOPS.get(key)
    if loop is None:
        import cloudpickle

        loop = _LOOPS[key] = cloudpickle.loads(payload)
        while len(_LOOPS) > 4:
            _LOOPS.pop(next(iter(_LOOPS)))
    return loop


def _chunk_columns(loop, T, scen, batch_kw, backend, threads=None):
    """Run one chunk (in-process or on a Dask worker); returns the metric/status columns.

    ``threads``: compute threads of the compiled step (a Dask task passes 1: the worker's
    ``threads_per_worker`` task threads are its compute threads; see :mod:`spherectl.sim.compiled.threads`).
    """
    import contextlib

    if isinstance(loop, (bytes, bytearray)):
        loop = _unpickled(bytes(loop))
    limit = contextlib.nullcontext()
    if threads is not None:
        from .compiled.threads import thread_limit

        limit = thread_limit(threads)
    with _numba_plant.backend(backend), limit:
        res = run_batch(loop, T, scen, keep=False, progress=False, **batch_kw)
    cols = {"status": res.status, "reason": res.reason, "t_fail": res.t_fail}
    cols.update(res.metrics)
    return cols


def _fingerprint(loop_fp, T, scen, batch_kw, backend):
    h = hashlib.sha256()
    h.update(repr((loop_fp, np.asarray(T).tolist(), sorted(batch_kw.items()), backend)).encode())
    for k in sorted(scen):
        v = scen[k]
        h.update(k.encode())
        for a in (v if isinstance(v, ParamBatch) else (v,)):
            a = np.ascontiguousarray(a)
            h.update(str(a.dtype).encode() + str(a.shape).encode())
            h.update(a.tobytes())
    return h.hexdigest()


def _prepare_out_dir(out_dir):
    """``out_dir`` as a path string, the folder created if needed; ``TypeError``/``ValueError`` naming ``out_dir``."""
    if isinstance(out_dir, bytes) or not isinstance(out_dir, (str, os.PathLike)):
        raise TypeError(f"out_dir must be a folder path (str or os.PathLike) or None, got {out_dir!r}")
    path = os.fspath(out_dir)
    if not isinstance(path, str) or not path.strip():
        raise ValueError(f"out_dir must name a folder, got {out_dir!r} (pass None to keep the chunks in memory only)")
    if os.path.exists(path) and not os.path.isdir(path):
        raise ValueError(f"out_dir {path!r} exists and is not a folder; give a folder for the study chunks")
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"out_dir {path!r} cannot be created: {exc.strerror or exc}") from exc
    if not os.access(path, os.W_OK | os.X_OK):
        raise ValueError(f"out_dir {path!r} is not writable")
    return path


def _save_chunk(path, cols, fp, loop_fp):
    """Write a chunk atomically: a temporary file in the same directory, then ``os.replace``."""
    folder = os.path.dirname(path) or "."
    if not os.path.isdir(folder):
        raise FileNotFoundError(f"out_dir {folder!r} disappeared during the study (deleted or moved while it ran); "
                                f"chunk {os.path.basename(path)} could not be written. Rerun with the same out_dir "
                                "to resume from the chunks that are still there")
    fd, tmp = tempfile.mkstemp(prefix=os.path.basename(path) + ".", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez(f, __fingerprint__=np.array(fp), __loop__=np.array(loop_fp),
                     **{f"c_{k}": np.asarray(v) for k, v in cols.items()})
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


_REQUIRED = ("status", "reason", "t_fail")


def _load_chunk(path, fp, loop_fp, rows):
    """``(columns, None)`` for a valid chunk of ``rows`` rows with fingerprint ``fp``, else ``(None, reason)``."""
    try:
        with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as z:  # own handle: closed on BadZipFile too
            files = set(z.files)
            if "__fingerprint__" not in files:
                return None, "it has no fingerprint (not a spherectl study chunk)"
            if str(z["__fingerprint__"]) != fp:
                if "__loop__" in files and str(z["__loop__"]) != loop_fp:
                    return None, "it was computed for a different loop (block parameters or wiring differ)"
                return None, "it was computed for different scenarios, horizon or settings"
            cols = {k[2:]: np.asarray(z[k]) for k in z.files if k.startswith("c_")}  # reads (and CRC-checks) all
    except Exception as exc:  # BadZipFile, EOFError, zlib.error, ValueError, OSError, ...: unreadable
        return None, f"it cannot be read ({type(exc).__name__}: {exc})"
    missing = [k for k in _REQUIRED if k not in cols]
    short = [k for k, v in cols.items() if v.ndim < 1 or v.shape[0] != rows]
    if missing or short:
        return None, f"it is incomplete (missing columns {missing}, wrong length {short}; expected {rows} rows)"
    return cols, None


def run_study(loop: control.InterconnectedSystem, T: float | np.typing.ArrayLike, scenarios: Mapping[str, Any] | None = None, *,
              n: int | None = None, chunk_size: int = 256, client: Any = None, scheduler: str | None = None,
              out_dir: str | os.PathLike[str] | None = None, progress: bool | None = None,
              columns: Mapping[str, Any] | None = None, **batch_kw: Any) -> Table:
    """Run a scenario set in chunks and return one table row per scenario.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        Sampled loop (see :func:`~spherectl.sim.batch.run_batch`).
    T : float
        Horizon (s).
    scenarios : dict, optional
        Scenario set (``"block.field"`` -> values stacked over scenarios).
    n : int, optional
        Number of scenarios when ``scenarios`` is empty.
    chunk_size : int
        Scenarios per batch (memory ~ chunk_size x a few kB, plus the HF-fraction DFT buffers).
    client : distributed.Client, optional
        Run the chunks as Dask tasks on this client.
    scheduler : str, optional
        Address (``"tcp://host:8786"``) of a Dask scheduler to connect to (closed afterwards).
    out_dir : str or path, optional
        Write each finished chunk there and skip chunks already written by a previous run.
        The folder is created if needed; an empty path, a path that is a file or an
        unwritable folder is refused (``ValueError``), and a folder deleted while the
        study runs raises ``FileNotFoundError`` naming it.
    progress : bool or None
        tqdm bar counting finished runs (scenarios; advanced chunk by chunk, resumed chunks counted at once;
        None: when stderr is a terminal or in Jupyter). It appears once the study has taken 2 s (tqdm's
        ``delay``), so short studies print nothing.
    columns : dict, optional
        Extra scenario-description columns (default :func:`scenario_columns`).
    **batch_kw
        Passed to :func:`~spherectl.sim.batch.run_batch` (``t_start``, ``cutoff``, ``hf``,
        ``qdot_max``, ``cos_margin``, ``precompute``).

    Returns
    -------
    Table
        Columns ``scenario``, the scenario parameters, ``status``, ``reason``,
        ``t_fail`` and the metrics (``e_rms[0..2]``, ``tau_hf[0..2]``, ...).
    """
    scen = _normalise(scenarios)
    if n is not None:
        n = check_count(n, "n")
    N = check_count(scenario_count(scen, n), "the number of scenarios")
    chunk_size = check_count(chunk_size, "chunk_size")
    bounds = [(a, min(a + chunk_size, N)) for a in range(0, N, chunk_size)]
    backend = _numba_plant.get_backend()
    if out_dir is not None:
        out_dir = _prepare_out_dir(out_dir)
    loop_fp = loop_fingerprint(loop) if out_dir is not None else ""
    chunks = []
    for a, b in bounds:
        sub = take_scenarios(scen, np.arange(a, b)) if scen else {}
        kw = dict(batch_kw)
        if not scen:
            kw["n"] = b - a
        chunks.append((sub, kw, _fingerprint(loop_fp, T, sub, kw, backend) + f"-{a}-{b}"))
    results = [None] * len(chunks)
    paths = [None] * len(chunks)
    if out_dir is not None:
        for c, (_, _, fp) in enumerate(chunks):
            paths[c] = os.path.join(out_dir, f"chunk_{c:05d}.npz")
            if os.path.exists(paths[c]):
                results[c], why = _load_chunk(paths[c], fp, loop_fp, bounds[c][1] - bounds[c][0])
                if why is not None:
                    warnings.warn(f"study chunk {paths[c]} is recomputed: {why}", StudyChunkWarning, stacklevel=2)
    todo = [c for c in range(len(chunks)) if results[c] is None]
    runs = [b - a for a, b in bounds]
    bar = _progress(progress, sum(runs), "study runs")  # counts runs (scenarios), not chunks
    if bar is not None:
        bar.update(sum(runs[c] for c in range(len(chunks)) if c not in todo))

    def done(c, cols):
        results[c] = cols
        if paths[c] is not None:
            _save_chunk(paths[c], cols, chunks[c][2], loop_fp)
        if bar is not None:
            bar.update(runs[c])

    own_client = None
    try:
        if todo and (client is not None or scheduler is not None):
            from distributed import Client, as_completed

            if client is None:
                client = own_client = Client(scheduler)
            import cloudpickle

            # hash=False: a fresh key per study. A content-derived key is reused by the next study on the
            # same client while the scheduler is still releasing it (the first study's future was dropped),
            # and the workers then lose the data: "Could not find data ['bytes-...']", FutureCancelledError.
            payload = client.scatter(cloudpickle.dumps(loop), broadcast=True, hash=False)
            futs = {client.submit(_chunk_columns, payload, T, chunks[c][0], chunks[c][1], backend, 1, pure=False): c
                    for c in todo}
            for fut in as_completed(futs):
                done(futs[fut], fut.result())
        else:
            for c in todo:
                done(c, _chunk_columns(loop, T, chunks[c][0], chunks[c][1], backend))
    finally:
        if bar is not None:
            bar.close()
        if own_client is not None:
            own_client.close()
    merged = {k: np.concatenate([np.asarray(r[k]) for r in results]) for k in results[0]}
    desc = scenario_columns(scen) if columns is None else dict(columns)
    table = {"scenario": np.arange(N)}
    table.update(desc)
    table.update(merged)
    table["status"] = table["status"].astype(str)
    table["reason"] = table["reason"].astype(str)
    return Table(table)


# ---------------------------------------------------------------- study builders

def _block_names(loop):
    if not hasattr(loop, "syslist"):
        raise TypeError(f"loop must be an interconnected loop (closed_loop or control.interconnect), "
                        f"got {type(loop).__name__}")
    return [s.name for s in loop.syslist]


#: Default ``noise`` of :func:`monte_carlo` and :func:`sweep`: the block ``"disturbance"`` if the loop has one.
_DEFAULT_NOISE = "disturbance"


class _DefaultNoise(str):
    """The default ``noise`` argument: quietly skipped when the loop has no such block."""


def _noise_block(noise, names):
    """The name of the noise block whose seed a study varies, or None (``noise=None``, or no default block)."""
    if noise is None:
        return None
    if isinstance(noise, _DefaultNoise):
        return str(noise) if str(noise) in names else None
    if not isinstance(noise, str):
        raise TypeError(f"noise must be the name of the loop's noise block (str) or None, got {noise!r}")
    if noise not in names:
        raise ValueError(f"noise: no block named {noise!r} in the loop (its seed would not vary, every run would "
                         f"share one noise); blocks are {names}; pass noise=None to keep the noise fixed")
    return noise


def _seed_streams(seed, n):
    ss = np.random.SeedSequence(seed)
    return ss.spawn(n)


def monte_carlo(loop: control.InterconnectedSystem, T: float | np.typing.ArrayLike, n: int, *, seed: int = 0, rel: float = 0.3,
                fields: Sequence[str] = ("Ia", "Ip"), plant: str = "motor", nominal: MotorParams | None = None,
                noise: str | None = _DefaultNoise(_DEFAULT_NOISE), extra: Mapping[str, Any] | None = None,
                **study_kw: Any) -> Table:
    """Monte Carlo over perturbed plants and noise seeds.

    Scenario ``i`` uses ``nominal.perturbed(rel, seed=<stream i of seed>, fields=fields)``
    as the plant parameters (block ``plant``) and, if the loop has a noise block
    ``noise``, the noise seed ``seed * 1_000_003 + i``.

    Parameters
    ----------
    loop : control.InterconnectedSystem
    T : float
    n : int
        Number of runs.
    seed : int
        Master seed (the study is reproducible from it).
    rel, fields
        Relative uniform perturbation of the rotor parameters (see :meth:`MotorParams.perturbed`);
        ``rel=0`` keeps the plant nominal.
    plant : str
        Name of the plant block.
    nominal : MotorParams, optional
        Default: the loop plant's own parameters.
    noise : str or None
        Name of the noise block whose ``seed`` is varied (None: keep it). The
        default ``"disturbance"`` is skipped when the loop has no such block; a
        name given explicitly must be a block of the loop.
    extra : dict, optional
        More scenario values (stacked over the ``n`` runs).
    **study_kw
        Passed to :func:`run_study` (``chunk_size``, ``client``, ``out_dir``, ...).

    Returns
    -------
    Table
        Per run: parameters, noise seed, status and metrics; use ``table.summary()``
        for the distributions of e.g. ``e_rms_total``, ``tau_tv[0]``, ``tau_energy[0]``.
    """
    n = check_count(n, "n")
    seed = check_count(seed, "seed", minimum=0)
    names = _block_names(loop)
    scen = {}
    if rel:
        if nominal is None:
            if plant not in names:
                raise ValueError(f"plant: no block named {plant!r} in the loop; blocks are {names}")
            nominal = getattr(loop.syslist[names.index(plant)], "kernel", None)
            nominal = getattr(nominal, "params", None)
        if not isinstance(nominal, MotorParams):
            raise TypeError("nominal must be a MotorParams (the plant's parameters are batched already)")
        streams = _seed_streams(seed, n)
        scen[f"{plant}.params"] = MotorParams.stack(
            [nominal.perturbed(rel, seed=np.random.default_rng(s), fields=fields) for s in streams])
    noise = _noise_block(noise, names)
    if noise is not None:
        scen[f"{noise}.seed"] = np.uint64(seed) * np.uint64(1_000_003) + np.arange(n, dtype=np.uint64)
    scen.update(extra or {})
    return run_study(loop, T, scen, n=n, **study_kw)


def sweep(loop: control.InterconnectedSystem, T: float | np.typing.ArrayLike, grid: Mapping[str, Any], *, mode: str = "product", repeat: int = 1,
          seed: int | None = None, noise: str | None = _DefaultNoise(_DEFAULT_NOISE), **study_kw: Any) -> Table:
    """Sweep over a grid of kernel fields (lambda, K, phi, noise power, ...).

    Parameters
    ----------
    loop : control.InterconnectedSystem
    T : float
    grid : dict
        ``{"block.field": values}``, e.g. ``{"surface.lam+equivalent.kd": [10, 20, 40],
        "switching.K": [0.002, 0.004], "disturbance.power": [1e-10, 1e-9]}``; each value
        is a scalar or a per-axis triple.
    mode : {"product", "zip"}
        Full factorial grid or element-wise pairing.
    repeat : int
        Runs per grid point (with different noise seeds when ``seed`` is given).
    seed : int, optional
        Noise seeds ``seed * 1_000_003 + j`` for the ``repeat`` runs of each point.
    noise : str or None
        Name of the noise block whose seed varies with ``seed`` (as for :func:`monte_carlo`).
    **study_kw
        Passed to :func:`run_study`.

    Returns
    -------
    Table
        One row per scenario: the grid values, status and metrics.
    """
    if not isinstance(grid, dict):
        raise TypeError(f"grid must be a dict {{'block.field': values}}, got {type(grid).__name__}")
    if not grid:
        raise ValueError("grid must name at least one 'block.field' to sweep")
    keys = list(grid)
    vals = []
    for k in keys:
        v = grid[k]
        if isinstance(v, (str, bytes, dict)) or np.ndim(v) == 0 and not isinstance(v, (list, tuple)):
            raise TypeError(f"grid[{k!r}] must be a list of values to sweep, got {v!r}")
        v = list(v)
        if not v:
            raise ValueError(f"grid[{k!r}] is empty: give at least one value to sweep")
        vals.append(v)
    if mode == "product":
        import itertools

        combos = list(itertools.product(*vals))
    elif mode == "zip":
        if len({len(v) for v in vals}) > 1:
            raise ValueError("mode='zip' needs equally long value lists")
        combos = list(zip(*vals))
    else:
        raise ValueError(f"mode must be 'product' or 'zip', got {mode!r}")
    repeat = check_count(repeat, "repeat")
    if seed is not None:
        seed = check_count(seed, "seed", minimum=0)
    scen = {}
    for j, k in enumerate(keys):
        try:
            scen[k] = np.repeat(np.asarray([c[j] for c in combos], float), repeat, axis=0)
        except (TypeError, ValueError) as exc:
            raise TypeError(f"grid[{k!r}] values must be real numbers or per-axis triples of one shape: {exc}") from None
    n = len(combos) * repeat
    names = _block_names(loop)
    noise = _noise_block(noise, names)
    if seed is not None and noise is not None:
        scen[f"{noise}.seed"] = np.tile(np.uint64(seed) * np.uint64(1_000_003) + np.arange(repeat, dtype=np.uint64),
                                        len(combos))
    return run_study(loop, T, scen, n=n, **study_kw)
