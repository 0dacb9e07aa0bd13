"""The spherectl command line."""
import numpy as np
import pytest

from spherectl.cli import main
from spherectl.fuzzy import paper_fis, read_fis


def test_simulate_writes_csv_with_named_columns(tmp_path, capsys):
    out = tmp_path / "run.csv"
    assert main(["simulate", "--controller", "smc-bl", "--T", "0.5", "--csv", str(out), "--gain", "lam=15"]) == 0
    header = out.read_text().splitlines()[0].split(",")
    assert header[0] == "t (s)" and "e[0] (rad)" in header and "tau[2] (N m)" in header
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert data.shape[0] == 501
    assert "rms_e_deg" in capsys.readouterr().out


def test_fis_export_round_trips(tmp_path):
    out = tmp_path / "paper.fis"
    assert main(["fis", "export", "--out", str(out)]) == 0
    back = read_fis(out)
    pts = np.random.default_rng(0).uniform([-1, -6], [1, 6], (50, 2))
    np.testing.assert_allclose(back(pts[:, 0], pts[:, 1]), paper_fis()(pts[:, 0], pts[:, 1]), atol=1e-9)


def test_fis_show_and_plot(tmp_path, capsys):
    assert main(["fis", "show"]) == 0
    assert "Table 2 vs this FIS" in capsys.readouterr().out
    assert main(["fis", "plot", "--out", str(tmp_path / "s.png")]) == 0
    assert (tmp_path / "s.png").stat().st_size > 0


@pytest.mark.parametrize("argv", [["simulate", "--controller", "lqr"], ["simulate", "--dt", "-1"],
                                  ["simulate", "--gain", "lam"], ["simulate", "--T", "0.2", "--gain", "lam=-3"],
                                  ["fis", "dance"], ["fis", "export", "--table2"], []])
def test_bad_options_exit_with_usage_error(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert "error" in capsys.readouterr().err


# ------------------------------------------------------------------------- issue 14: help, version, formats
import csv  # noqa: E402
import os  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import spherectl  # noqa: E402
from spherectl import cli  # noqa: E402

SNAPSHOTS = Path(__file__).parent / "fixtures" / "cli_help"
HELP_CASES = {"main": ["--help"], "reproduce": ["reproduce", "--help"], "simulate": ["simulate", "--help"],
              "fis": ["fis", "--help"], "tune": ["tune", "--help"]}


def _help(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 0
    return capsys.readouterr().out


@pytest.fixture
def fixed_help(monkeypatch):
    """Help text independent of the terminal, the version and the preset list (others add presets)."""
    monkeypatch.setenv("COLUMNS", "100")
    monkeypatch.setattr("spherectl.controllers.presets.PRESETS", ("smc", "proposed"))
    monkeypatch.setattr(cli, "_version", lambda: "spherectl VERSION")


@pytest.mark.parametrize("case", sorted(HELP_CASES))
def test_help_snapshot(case, capsys, fixed_help):
    """The help of each command against its stored snapshot.

    After a deliberate change, regenerate with ``SPHERECTL_UPDATE_SNAPSHOTS=1 pytest tests/test_cli.py``.
    """
    text = _help(HELP_CASES[case], capsys)
    path = SNAPSHOTS / f"{case}.txt"
    if os.environ.get("SPHERECTL_UPDATE_SNAPSHOTS") == "1":
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    if sys.version_info[:2] != (3, 11):
        pytest.skip("argparse's layout differs between Python versions; snapshots are from 3.11")
    assert text == path.read_text()


def test_help_shows_defaults_and_keeps_examples_per_command(capsys, fixed_help):
    sim = _help(["simulate", "--help"], capsys)
    for option, default in [("--dt", "0.001"), ("--duration", "8.0"), ("--radius", "20.0"), ("--controller", "proposed"),
                            ("--noise", "0.0"), ("--seed", "1")]:
        line = next(ln for ln in sim.splitlines() if ln.strip().startswith(option))
        block = sim[sim.index(line):].split("\n  --")[0]
        assert f"(default: {default})" in block, option
    assert "spherectl reproduce" not in sim and "spherectl fis" not in sim
    fis = _help(["fis", "--help"], capsys)
    assert "spherectl simulate" not in fis and "--force" in fis
    top = _help(["--help"], capsys)
    assert "spherectl COMMAND --help" in top


def test_version(capsys):
    text = _help(["--version"], capsys)
    import control

    assert text.split()[:2] == ["spherectl", spherectl.__version__]
    assert control.__version__ in text


def test_fis_export_refuses_to_overwrite_without_force(tmp_path, capsys):
    out = tmp_path / "paper.fis"
    out.write_text("keep me")
    with pytest.raises(SystemExit) as exc:
        main(["fis", "export", "--out", str(out)])
    assert exc.value.code == 2 and "--force" in capsys.readouterr().err
    assert out.read_text() == "keep me"
    assert main(["fis", "export", "--out", str(out), "--force"]) == 0
    assert read_fis(out).name  # a real .fis file now


def test_fis_show_table2_prints_the_printed_table(capsys):
    """The grid printed by ``fis show --table2`` equals the paper's Table 2 as typed in (package CSV)."""
    assert main(["fis", "show", "--table2"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert "LookupFIS(" not in "\n".join(lines)
    head = next(i for i, ln in enumerate(lines) if ln.startswith("e \\ edot"))
    edot = [float(v) for v in lines[head].split()[3:]]
    rows = [[float(v) for v in ln.split()] for ln in lines[head + 2:head + 15]]
    src = Path(spherectl.fuzzy.__file__).parent / "data" / "table2_lookup.csv"
    with open(src) as f:
        table = list(csv.reader(f))
    assert edot == [float(v) for v in table[0][1:]]
    assert rows == [[float(v) for v in r] for r in table[1:]]


def test_csv_precision_and_units(tmp_path):
    """7 significant digits: the file reproduces the simulation to a relative 5e-7."""
    from spherectl.experiments.scenario import Case, run

    out = tmp_path / "run.csv"
    assert main(["simulate", "--controller", "pid", "--T", "0.3", "--csv", str(out)]) == 0
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    ref = run(Case("cli", "pid", seed=1, radius_deg=20.0, period=4.0, dt=1e-3, T=0.3, t_start=0.15)).response
    full = np.column_stack([ref.time, ref.outputs.T])
    np.testing.assert_allclose(data, full, rtol=5e-7, atol=1e-12 * np.abs(full).max())
    header = out.read_text().splitlines()[0].split(",")
    assert all(h.endswith(")") for h in header)  # every column of this loop has a unit
    assert "qd_ddot[1] (rad/s^2)" in header and "qdot[0] (rad/s)" in header


@pytest.fixture
def no_simulation(monkeypatch):
    """Fail if a simulation or the reproduction starts (paths must be checked first)."""
    def boom(*a, **k):
        raise AssertionError("work started before the output paths were checked")

    import importlib

    monkeypatch.setattr(importlib.import_module("spherectl.experiments.scenario"), "run", boom)
    monkeypatch.setattr(importlib.import_module("spherectl.experiments.reproduce"), "reproduce", boom)


@pytest.mark.parametrize("argv, message", [
    (["simulate", "--csv", "{tmp}/missing/run.csv"], "does not exist"),
    (["simulate", "--csv", "{tmp}/afile/run.csv"], "does not exist"),
    (["simulate", "--csv", "{tmp}"], "is a directory"),
    (["simulate", "--csv", ""], "empty"),
    (["simulate", "--plot", "{tmp}"], "is a directory"),
    (["simulate", "--plot", "{tmp}/run"], "must end in one of"),
    (["simulate", "--plot", "{tmp}/run.jpeg"], "must end in one of"),
    (["reproduce", "--out", ""], "empty"),
    (["reproduce", "--out", "{tmp}/afile"], "not a folder"),
    (["reproduce", "--out", "{tmp}/afile/sub"], "not a folder"),
    (["fis", "plot", "--out", "{tmp}"], "is a directory"),
    (["fis", "export", "--out", "{tmp}/paper.txt"], ".fis"),
])
def test_bad_output_paths_are_refused_before_any_work(argv, message, tmp_path, capsys, no_simulation):
    (tmp_path / "afile").write_text("x")
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert message in err and ("--csv" in err or "--plot" in err or "--out" in err)


@pytest.mark.skipif(not Path("/proc/self").exists(), reason="needs /proc (a folder nobody can write in)")
def test_unwritable_folder_is_refused(capsys, no_simulation):
    with pytest.raises(SystemExit) as exc:
        main(["simulate", "--csv", "/proc/spherectl-run.csv"])
    assert exc.value.code == 2 and "cannot write" in capsys.readouterr().err


def test_plot_path_printed_is_the_path_written(tmp_path, capsys):
    out = tmp_path / "run.svg"
    assert main(["simulate", "--controller", "pid", "--T", "0.2", "--plot", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    assert out.read_text().lstrip().startswith("<?xml") and list(tmp_path.iterdir()) == [out]


@pytest.mark.parametrize("value", ["0", "-2", "two", "1.5"])
def test_reproduce_jobs_must_be_a_positive_integer_or_auto(value, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["reproduce", "--quick", "--jobs", value, "--out", "/tmp/never-written"])
    assert exc.value.code == 2
    assert f"--jobs: must be a positive integer or 'auto', got '{value}'" in capsys.readouterr().err


def test_reproduce_tuned_and_no_tuned_exclude_each_other(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["reproduce", "--tuned", "--no-tuned"])
    assert exc.value.code == 2 and "not allowed with argument" in capsys.readouterr().err


# ------------------------------------------------------------------------- issue 25 / issue 24 items 18-19
def test_tune_help_is_plain_text_with_examples_and_colon_defaults(capsys, fixed_help):
    text = _help(["tune", "--help"], capsys)
    assert "``" not in text and ":func:" not in text and "::" not in text  # no reST
    assert "examples:" in text and "spherectl tune --preset" in text
    assert "(default: 1000)" in text and "(default 1000)" not in text and "(default: )" not in text
    for cmd in ("simulate", "reproduce", "fis"):
        assert "(default " not in _help([cmd, "--help"], capsys)  # one spelling everywhere


def test_duration_option_and_hidden_T_alias(tmp_path, capsys):
    text = _help(["simulate", "--help"], capsys)
    assert "--duration" in text and "--T " not in text
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    assert main(["simulate", "--controller", "pid", "--duration", "0.2", "--csv", str(a)]) == 0
    assert main(["simulate", "--controller", "pid", "--T", "0.2", "--csv", str(b)]) == 0
    assert a.read_text() == b.read_text() and len(a.read_text().splitlines()) == 1 + 201


def test_printed_metrics_have_units_and_json_matches_them(capsys):
    import json

    assert main(["simulate", "--controller", "pid", "--duration", "0.2"]) == 0
    lines = {ln.split()[0]: ln.split()[1:] for ln in capsys.readouterr().out.splitlines() if ln.strip()}
    assert lines["rms_e_deg"][1] == "deg" and lines["max_tau"][1:] == ["N", "m"]
    assert lines["energy"][1] == "N^2" and lines["status"] == ["ok"]
    assert main(["simulate", "--controller", "pid", "--duration", "0.2", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["units"]["rms_e_deg"] == "deg" and doc["metrics"]["status"] == "ok"
    assert float(lines["rms_e_deg"][0]) == pytest.approx(doc["metrics"]["rms_e_deg"], rel=1e-5)


def test_python_dash_m_spherectl_runs_the_cli():
    import subprocess

    out = subprocess.run([sys.executable, "-m", "spherectl", "--version"], capture_output=True, text=True,
                         timeout=120, env={**os.environ, "PYTHONPATH": str(Path(spherectl.__file__).parents[1])})
    assert out.returncode == 0 and out.stdout.split()[:2] == ["spherectl", spherectl.__version__]


@pytest.mark.parametrize("argv, message", [
    (["simulate", "--csv", "{tmp}/run.txt"], "must end in one of .csv"),          # issue 24 item 18: suffix
    (["simulate", "--csv", "{tmp}/old.csv"], "exists; pass --force"),           # issue 24 item 18: overwrite
    (["simulate", "--plot", "{tmp}/old.png"], "exists; pass --force"),
    (["fis", "plot", "--out", "{tmp}/old.png"], "exists; pass --force"),
    (["tune", "--budget", "10", "--out", "{tmp}/old.json"], "exists; pass --force"),
    (["tune", "--budget", "10", "--out", "{tmp}/gains.txt"], "must end in one of .json"),
    (["reproduce", "--out", "{tmp}/nonexistent/deep/path"], "does not exist"),  # issue 24 item 19
])
def test_one_output_policy_for_every_command(argv, message, tmp_path, capsys, no_simulation, monkeypatch):
    """Existing files need --force in every command; a folder's missing parent is a usage error; no work."""
    import importlib

    monkeypatch.setattr(importlib.import_module("spherectl.tuning.tune"), "tune_presets",
                        lambda *a, **k: (_ for _ in ()).throw(AssertionError("tuning started")))
    for name in ("old.csv", "old.png", "old.json"):
        (tmp_path / name).write_text("keep me")
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2 and message in capsys.readouterr().err
    assert all((tmp_path / n).read_text() == "keep me" for n in ("old.csv", "old.png", "old.json"))
    assert not (tmp_path / "nonexistent").exists()


def test_force_overwrites_and_a_new_last_folder_is_created(tmp_path, capsys):
    old = tmp_path / "old.csv"
    old.write_text("keep me")
    assert main(["simulate", "--controller", "pid", "--duration", "0.1", "--csv", str(old), "--force"]) == 0
    assert old.read_text().startswith("t (s)")
    assert cli.check_output_dir(str(tmp_path / "new"), "--out") == tmp_path / "new"  # one level: allowed


def test_reproduce_prints_what_it_does_first(tmp_path, capsys, monkeypatch):
    """The first line names the work (stderr, flushed) before the experiments are even imported."""
    import importlib

    mod = importlib.import_module("spherectl.experiments.reproduce")
    seen = {}

    def fake(out, **kw):
        seen["err"] = capsys.readouterr().err
        seen["kw"] = kw
        return {"claims": [{"claim": 1, "verdict": "supported"}], "files": []}

    monkeypatch.setattr(mod, "reproduce", fake)
    assert main(["reproduce", "--out", str(tmp_path / "r")]) == 0
    assert "spherectl reproduce: writing into" in seen["err"]
    assert seen["kw"]["tuned"] is True  # the complete job by default
    assert seen["kw"]["realistic"] == "auto"
    for flag, want in (("--realistic", True), ("--no-realistic", False)):
        assert main(["reproduce", "--out", str(tmp_path / "r"), flag]) == 0
        assert seen["kw"]["realistic"] is want
    with pytest.raises(SystemExit):
        main(["reproduce", "--realistic", "--no-realistic"])
    assert main(["reproduce", "--out", str(tmp_path / "r"), "--json"]) == 0
    import json

    assert json.loads(capsys.readouterr().out)["claims"] == [{"claim": 1, "verdict": "supported"}]


def test_reproduce_plan_line_announces_compilation_on_an_empty_cache(tmp_path, monkeypatch):
    from spherectl import _backend
    import importlib

    rep = importlib.import_module("spherectl.experiments.reproduce")

    monkeypatch.setenv("SPHERECTL_CACHE_DIR", str(tmp_path / "empty"))
    monkeypatch.setattr(_backend, "use_numba", lambda: True)
    line = rep._plan_line(False, True, True, "auto", False)
    assert "tuned comparison" in line and "compiling the loop steps (first run only" in line
    (tmp_path / "empty" / "spherectl_loop_0.py").write_text("")
    assert "reusing the 1 compiled loop steps" in rep._plan_line(False, True, True, "auto", False)
    monkeypatch.setattr(_backend, "use_numba", lambda: False)
    assert "engine: NumPy" in rep._plan_line(True, False, True, 1, False)
