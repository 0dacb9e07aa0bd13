"""`spherectl tune`: same file twice, usage errors, provenance."""
import json

import pytest

from spherectl.cli import main


def test_tune_twice_gives_the_same_file(tmp_path, capsys):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    for out in (a, b):
        assert main(["tune", "--preset", "ctc", "--budget", "10", "--seed", "3", "--provisional", "--train", "circle",
                     "--train-scenarios", "2", "--offset-scenarios", "1", "--horizon", "1", "--out", str(out)]) == 0
    assert a.read_text() == b.read_text()
    doc = json.loads(a.read_text())
    assert doc["provenance"]["budget"] == 10 and doc["provenance"]["seed"] == 3
    assert doc["provenance"]["status"] == "provisional"
    e = doc["presets"]["ctc"]
    assert set(e["gains"]) == {"omega", "zeta"} and e["status"] == "provisional"
    assert e["provenance"]["n_evaluations"] <= 10
    tr = e["provenance"]["train"]
    assert tr["train"]["n"] == 2 and tr["train"]["T"] == 1.0
    assert tr["train-offset"]["n"] == 1 and tr["train-offset"]["initial_offset_deg"] == [10.0, -10.0, 10.0]
    assert "objective" in capsys.readouterr().out


@pytest.mark.parametrize("argv, msg", [
    (["tune", "--budget", "5"], "budget"),
    (["tune", "--seed", "-1"], "seed"),
    (["tune", "--preset", "nope", "--budget", "10"], "unknown preset"),
    (["tune", "--horizon", "0"], "horizon"),
    (["tune", "--offset-scenarios", "-1"], "offset-scenarios"),
])
def test_usage_errors(argv, msg, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert msg in capsys.readouterr().err
