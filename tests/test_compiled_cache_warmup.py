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
    assert labels == ["smc (ideal)", "smc (coils)", "smc (realistic)"]
    with pytest.raises(ValueError, match="unknown preset"):
        warmup_structures(["nope"])
    with pytest.raises(SystemExit):
        main(["warmup", "--preset", "nope"])
    assert "unknown preset" in capsys.readouterr().err


@pytest.mark.slow
def test_first_run_announces_then_warm_run_is_quiet(tmp_path):
    env = dict(os.environ, SPHERECTL_CACHE_DIR=str(tmp_path), PYTHONPATH=os.getcwd())
    cmd = [sys.executable, "-c", "from spherectl.cli import main; main(['warmup', '--preset', 'smc-bl'])"]
    first = subprocess.run(cmd, env=env, capture_output=True, text=True)
    assert first.returncode == 0, first.stderr
    assert "compiling the loop steps" in first.stderr
    again = subprocess.run(cmd, env=env, capture_output=True, text=True)
    assert again.returncode == 0 and "compiling the loop steps" not in again.stderr
    assert "3 loop structures ready" in again.stdout  # ideal, coils, realistic


_RACE = r"""
import os, sys, time
import numpy as np, spherectl as sc
from spherectl.sim.compiled import compile_loop
from spherectl.sim import FusedLoop
dt = 1e-3
loop = sc.closed_loop(sc.spherical_motor(dt=dt), sc.references.circle(0.35, 4.0, dt=dt),
                      sc.controller("pid", dt=dt))
cl = compile_loop(FusedLoop(loop))
# both processes reach the first compile together: each marks itself ready, then waits for the other
barrier = sys.argv[1]
open(os.path.join(barrier, str(os.getpid())), "w").close()
while len(os.listdir(barrier)) < 2:
    time.sleep(0.01)
cl.run_block(np.arange(3) * dt, np.ascontiguousarray(sc.sim.initial_state(loop)[None, :]), np.arange(3))
st = cl._step.stats
print(sum(st.cache_misses.values()), sum(st.cache_hits.values()))
"""


@pytest.mark.slow
def test_two_processes_compile_a_new_structure_once(tmp_path):
    # a step imported without machine code compiles under a lock file: of two processes that need the same
    # new structure at the same moment, one compiles and the other loads what it wrote (a numba cache hit)
    cache, barrier = tmp_path / "cache", tmp_path / "ready"
    cache.mkdir()
    barrier.mkdir()
    env = dict(os.environ, SPHERECTL_CACHE_DIR=str(cache))
    procs = [subprocess.Popen([sys.executable, "-c", _RACE, str(barrier)], env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for _ in range(2)]
    outs = [p.communicate() for p in procs]
    assert all(p.returncode == 0 for p in procs), [o[1][-2000:] for o in outs]
    misses, hits = zip(*[(int(a), int(b)) for a, b in (o[0].split() for o in outs)])
    assert sum(misses) == 1 and sum(hits) == 1, (misses, hits)
    assert any(f.endswith(".lock") for f in os.listdir(cache))
