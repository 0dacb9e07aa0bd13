"""The one compiled copy of the rotor dynamics (spherectl.motor._numba_dynamics) against independent truth:
the sympy Lagrangian model of test_motor_lagrange, viscous friction in Euler coordinates, an accurate ODE
solution; and spherectl without numba."""
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from spherectl.motor import MotorParams
from spherectl.motor.params import coefficients
from test_motor_lagrange import MODEL, _random_states, rel_err

pytest.importorskip("numba")
from spherectl.motor import _numba_dynamics as nd  # noqa: E402

FRICTION = np.array([3e-4, 1e-4, 2e-4])
PARAMS = [MotorParams(Ia=1.7e-3, Ip=1.1e-3, mass=2.0, com_offset=0.004),
          MotorParams(Ia=1.7e-3, Ip=1.1e-3, mass=2.0, com_offset=0.004, friction=FRICTION),
          MotorParams(Ia=2e-3, Ip=3e-3)]


def _truth(q, qd, p):
    """H and the bias ``N = rest + D qdot`` from the sympy Lagrangian (friction: viscous, Euler coordinates)."""
    args = (*q, *qd, p.Ia, p.Ip, p.mgl)
    H = np.array(MODEL["H"](*args), float)
    N = np.array(MODEL["rest"](*args), float).ravel() + np.broadcast_to(p.friction, (3,)) * qd
    return H, N


def _row_args(p):
    Ia, Ip, fr, mgl = coefficients(p)
    fr = np.broadcast_to(fr, (3,))
    return float(Ia), float(Ip), float(fr[0]), float(fr[1]), float(fr[2]), float(mgl)


@pytest.mark.parametrize("p", PARAMS)
def test_bias_inertia_inverse_forward_match_the_lagrangian(p):
    rng = np.random.default_rng(11)
    q, qd = _random_states(rng, 60)
    qdd = rng.normal(scale=5.0, size=(60, 3))
    Ia, Ip, f0, f1, f2, mgl = _row_args(p)
    for k in range(len(q)):
        H, N = _truth(q[k], qd[k], p)
        sb, cb = np.sin(q[k, 1]), np.cos(q[k, 1])
        b = nd.bias(q[k, 0], sb, cb, *qd[k], Ia, Ip, f0, f1, f2, mgl)
        assert rel_err(np.array(b), N) < 1e-12
        H00, H02 = nd.inertia(sb, cb, Ia, Ip)
        assert rel_err(np.array([[H00, 0, H02], [0, Ia, 0], [H02, 0, Ip]]), H) < 1e-12
        tau = nd.inverse(q[k, 0], q[k, 1], *qd[k], *qdd[k], Ia, Ip, f0, f1, f2, mgl)
        assert rel_err(np.array(tau), H @ qdd[k] + N) < 1e-12
        *acc, acb = nd.forward(q[k, 0], q[k, 1], *qd[k], *tau, Ia, Ip, f0, f1, f2, mgl)
        assert rel_err(np.array(acc), np.linalg.solve(H, np.array(tau) - N)) < 1e-9
        assert rel_err(np.array(acc), qdd[k]) < 1e-9  # forward undoes inverse
        assert acb == abs(cb)


def test_zoh_row_is_rk4_of_the_lagrangian_dynamics():
    """``substeps`` RK4 steps under a held torque approach the exact flow of H qdd + N = tau at 4th order."""
    p = PARAMS[1]
    x0 = np.array([0.3, -0.4, 0.2, 2.0, -1.5, 3.0])
    tau = np.array([0.01, -0.02, 0.005])

    def rhs(t, x):
        H, N = _truth(x[:3], x[3:], p)
        return np.concatenate([x[3:], np.linalg.solve(H, tau - N)])

    dt = 0.02
    exact = solve_ivp(rhs, (0, dt), x0, rtol=1e-13, atol=1e-15, method="DOP853").y[:, -1]
    errs = []
    for nsub in (2, 4, 8):
        *x1, bad = nd.zoh_row(*x0, *tau, *_row_args(p), dt / nsub, nsub, 1e-9)
        assert not bad
        errs.append(np.max(np.abs(np.array(x1) - exact)))
    assert errs[2] < 1e-9
    assert 12 < errs[0] / errs[1] < 20 and 12 < errs[1] / errs[2] < 20  # halving h divides the error by ~2^4


def test_zoh_row_flags_the_singularity_and_rows_equal_row():
    p = PARAMS[0]
    args = _row_args(p)
    *_, bad = nd.zoh_row(0.1, np.pi / 2 - 1e-12, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, *args, 1e-4, 2, 1e-9)
    assert bad
    rng = np.random.default_rng(5)
    x, tau = rng.normal(size=(7, 6)), rng.normal(scale=1e-2, size=(7, 3))
    Ia, Ip, f0, f1, f2, mgl = args
    rows = np.full(7, Ia), np.full(7, Ip), np.tile([f0, f1, f2], (7, 1)), np.full(7, mgl)
    out, flags = np.empty((7, 6)), np.empty(7, np.bool_)
    nd.zoh_rows(x, tau, *rows, 1e-3, 3, 1e-9, out, flags)
    for i in range(7):
        *xi, bi = nd.zoh_row(*x[i], *tau[i], *args, 1e-3, 3, 1e-9)
        assert np.array_equal(out[i], xi) and flags[i] == bi


def test_spherectl_imports_and_simulates_without_numba():
    """numba stays optional: with it unimportable, spherectl imports (without importing numba) and runs on NumPy;
    the compiled plant step says what is missing."""
    code = (
        "import sys; sys.modules['numba'] = None\n"
        "import numpy as np, spherectl as sc\n"
        "from spherectl.motor import _numba_plant\n"
        "assert not sc.sim.numba_available()\n"
        "loop = sc.closed_loop(sc.spherical_motor(dt=1e-3), sc.references.circle(0.2, 4.0, dt=1e-3),"
        " sc.controller('ctc', dt=1e-3))\n"
        "r = sc.simulate(loop, 0.05)\n"
        "print(r.method, bool(np.isfinite(r.outputs).all()))\n"
        "try:\n    _numba_plant._kernel()\nexcept ImportError as e:\n    print('ImportError', 'numba' in str(e))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["fused", "True", "ImportError", "True"]


def test_import_spherectl_does_not_import_numba():
    code = "import sys, spherectl; print('numba' in sys.modules, 'spherectl.motor._numba_dynamics' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["False", "False"]
