"""Compiled-step cache location, the compile announcement, `spherectl warmup` (issue 26)."""
import os
import subprocess
import sys

import pytest

pytest.importorskip("numba")

from spherectl.cli import main  # noqa: E402
from spherectl.sim.compiled import codegen  # noqa: E402
from spherectl.sim.compiled.warmup import warmup_structures  # noqa: E402


def test_cache_dir_order(monkeypatch, tmp_path):
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    monkeypatch.setenv("SPHERECTL_CACHE_DIR", str(tmp_path / "mine"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert codegen.cache_dir() == str(tmp_path / "mine")
    monkeypatch.delenv("SPHERECTL_CACHE_DIR")
    assert codegen.cache_dir() == str(tmp_path / "xdg" / "spherectl" / "compiled")
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert codegen.cache_dir() == str(tmp_path / "home" / ".cache" / "spherectl" / "compiled")
    assert os.path.isdir(tmp_path / "home" / ".cache" / "spherectl" / "compiled")


def test_announce_only_when_no_machine_code(monkeypatch, tmp_path, capsys):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    path = str(tmp_path / "spherectl_loop_abc.py")
    assert not codegen._has_machine_code(path, "spherectl_loop_abc")
    (tmp_path / "__pycache__").mkdir()
    (tmp_path / "__pycache__" / "spherectl_loop_abd.run-20.py311.nbi").write_bytes(b"")  # another module's
    assert not codegen._has_machine_code(path, "spherectl_loop_abc")
    (tmp_path / "__pycache__" / "spherectl_loop_abc.run-20.py311.nbi").write_bytes(b"")
    assert codegen._has_machine_code(path, "spherectl_loop_abc")
    monkeypatch.setattr(codegen, "_ANNOUNCED", [])
    codegen.announce_compile()
    codegen.announce_compile()  # once per process
    err = capsys.readouterr().err
    assert err.count("compiling the loop steps (first run only") == 1


def test_warmup_structures_and_bad_preset(capsys):
    labels = [lab for lab, _, _ in warmup_structures(["smc"])]
    assert labels == ["smc (ideal)", "smc (coils)"]
    with pytest.raises(ValueError, match="unknown preset"):
        warmup_structures(["nope"])
    with pytest.raises(SystemExit):
        main(["warmup", "--preset", "nope"])
    assert "unknown preset" in capsys.readouterr().err


@pytest.mark.slow
def test_first_run_announces_then_warm_run_is_quiet(tmp_path):
    env = dict(os.environ, SPHERECTL_CACHE_DIR=str(tmp_path), PYTHONPATH=os.getcwd())
    cmd = [sys.executable, "-c", "from spherectl.cli import main; main(['warmup', '--preset', 'smc-bl'])"]
    first = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=900)
    assert first.returncode == 0, first.stderr
    assert "compiling the loop steps" in first.stderr
    again = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=900)
    assert again.returncode == 0 and "compiling the loop steps" not in again.stderr
    assert "4 loop structures ready" in again.stdout
