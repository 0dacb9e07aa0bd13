"""The spherectl command line."""
import numpy as np
import pytest

from spherectl.cli import main
from spherectl.fuzzy import paper_fis, read_fis


def test_simulate_writes_csv_with_named_columns(tmp_path, capsys):
    out = tmp_path / "run.csv"
    assert main(["simulate", "--controller", "smc-bl", "--T", "0.5", "--csv", str(out), "--gain", "lam=15"]) == 0
    header = out.read_text().splitlines()[0].split(",")
    assert header[0] == "t" and "e[0]" in header and "tau[2]" in header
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
