"""Hypothesis over kernels, parameters, blocks and fuzzy systems: right answer or a clear refusal.

Issue 12, "Done when": zero silent non-finite results and zero exceptions escaping
from numpy, scipy or python-control internals. Right answers are checked against
independent relations: inverse dynamics undoes forward dynamics, kinetic energy
equals 1/2 qdot^T H qdot, a saturation clips, a lookup table returns its own nodes.
"""
import numpy as np
from hypothesis import example, given
from hypothesis import strategies as st

import spherectl as sc
from spherectl.motor.params import ParamBatch

from _refusal import FAST, any_floats, assert_finite, junk, motor_params, outcome, q_moderate, vec3

ARRAYS3 = st.one_of(q_moderate, vec3, st.lists(q_moderate, min_size=1, max_size=3))


# ---------------------------------------------------------------- dynamics

@FAST
@given(q=ARRAYS3, qdot=ARRAYS3, tau=ARRAYS3, params=motor_params(), tol=st.one_of(st.just(1e-6), junk))
def test_forward_dynamics_right_answer_or_refusal(q, qdot, tau, params, tol):
    qdd, exc = outcome(lambda: sc.forward_dynamics(q, qdot, tau, params, tol=tol), ("q", "qdot", "tau", "tol",
                                                                                    "forward dynamics"))
    if exc is not None:
        return
    assert_finite(qdd)
    q_, qd_, tau_ = (np.asarray(v, float) for v in (q, qdot, tau))
    if np.all(np.abs(np.cos(q_[..., 1])) > 1e-2):
        back = sc.inverse_dynamics(q_, qd_, qdd, params)
        scale = 1.0 + np.max(np.abs(tau_)) + params.Ia * (np.max(np.abs(qdd)) + np.max(np.abs(qd_)) ** 2)
        np.testing.assert_allclose(back, np.broadcast_to(tau_, back.shape), rtol=0, atol=1e-9 * scale)


@FAST
@given(q=ARRAYS3, qdot=ARRAYS3, params=motor_params())
def test_kinetic_energy_is_the_quadratic_form_or_refusal(q, qdot, params):
    T, exc = outcome(lambda: sc.kinetic_energy(q, qdot, params), ("q", "qdot", "kinetic_energy"))
    if exc is not None:
        return
    assert_finite(T)
    H = sc.inertia_matrix(np.asarray(q, float), params)
    qd = np.broadcast_to(np.asarray(qdot, float), H.shape[:-1])
    quad = 0.5 * np.einsum("...i,...ij,...j->...", qd, H, qd)
    np.testing.assert_allclose(T, quad, rtol=1e-9, atol=1e-12 * (1 + np.max(np.abs(quad))))
    assert np.all(np.asarray(T) >= -1e-12 * (1 + np.max(np.abs(quad))))


@FAST
@given(q=ARRAYS3, R=st.one_of(junk, st.lists(q_moderate, min_size=3, max_size=3)), tol=st.one_of(st.just(1e-6), junk))
def test_kinematics_right_answer_or_refusal(q, R, tol):
    Rq, exc = outcome(lambda: sc.rotation_matrix(q), ("q",))
    if exc is None:
        assert_finite(Rq)
        np.testing.assert_allclose(Rq @ np.swapaxes(Rq, -1, -2), np.broadcast_to(np.eye(3), Rq.shape), atol=1e-12)
    ang, exc = outcome(lambda: sc.euler_from_matrix(R, tol=tol), ("R", "tol", "euler_from_matrix"))
    if exc is None:
        assert_finite(ang)
        np.testing.assert_allclose(sc.rotation_matrix(ang), np.asarray(R, float), atol=1e-7)


# ---------------------------------------------------------------- parameters

FIELDS = ("Ia", "Ip", "friction", "mass", "com_offset", "g")


@FAST
@given(Ia=junk, Ip=junk, friction=vec3, mass=junk, com_offset=junk, g=st.one_of(st.just(9.81), junk))
def test_motor_params_valid_or_refused_naming_the_field(Ia, Ip, friction, mass, com_offset, g):
    p, exc = outcome(lambda: sc.MotorParams(Ia=Ia, Ip=Ip, friction=friction, mass=mass, com_offset=com_offset, g=g),
                     FIELDS)
    if exc is None:
        assert p.Ia > 0 and 0 < p.Ip <= 2 * p.Ia and np.all(p.friction >= 0) and p.friction.shape == (3,)
        assert_finite(p.Ia, p.Ip, p.friction, p.mass, p.com_offset, p.g, p.mgl)


@FAST
@given(Ia=st.lists(any_floats, min_size=1, max_size=3), ratio=st.lists(st.floats(0, 3), min_size=1, max_size=3),
       fr=st.floats(-1, 1), mgl=any_floats)
def test_param_batch_valid_or_refused(Ia, ratio, fr, mgl):
    n = min(len(Ia), len(ratio))
    Ia = np.array(Ia[:n])
    with np.errstate(all="ignore"):
        Ip = Ia * np.array(ratio[:n])
    b, exc = outcome(lambda: ParamBatch(Ia=Ia, Ip=Ip, friction=np.full((n, 3), fr), mgl=np.full(n, mgl)),
                     ("ParamBatch",))
    if exc is None:
        assert np.all(b.Ia > 0) and np.all((b.Ip > 0) & (0.5 * b.Ip <= b.Ia)) and np.all(b.friction >= 0)
        assert_finite(*b)
        qdd = sc.forward_dynamics(np.zeros((n, 3)), np.zeros((n, 3)), np.ones((n, 3)), b) if abs(mgl) < 1e6 else None
        if qdd is not None:  # at q = 0 with no rate: qdd = tau / (Ia, Ia, Ip) - coupling via sin(beta) = 0
            np.testing.assert_allclose(qdd[:, 1], (1.0 - 0.0) / b.Ia, rtol=1e-12)


@FAST
@given(rel=st.one_of(st.floats(0, 0.99), junk), seed=st.one_of(st.integers(0, 2**32), junk),
       fields=st.one_of(st.sampled_from(["Ia", ("Ia", "Ip"), ("friction",), "nope", ("Ia", 3)]), junk))
def test_perturbed_valid_or_refused(rel, seed, fields):
    p = sc.MotorParams(Ia=2e-3, Ip=1.5e-3, friction=1e-4)
    q, exc = outcome(lambda: p.perturbed(rel, seed=seed, fields=fields), ("rel", "seed", "fields", "field", "Ip"))
    if exc is None:
        assert isinstance(q, sc.MotorParams)
        assert_finite(q.Ia, q.Ip, q.friction)


# ---------------------------------------------------------------- blocks

@FAST
@given(kp=vec3, ki=st.one_of(st.just(0.0), vec3), kd=st.one_of(st.just(0.0), vec3), tf=st.one_of(st.just(0.01), junk),
       u_max=st.one_of(st.just(np.inf), vec3), dt=st.one_of(st.just(1e-3), junk), e=q_moderate)
def test_pid_block_right_answer_or_refusal(kp, ki, kd, tf, u_max, dt, e):
    blk, exc = outcome(lambda: sc.controllers.pid(kp, ki, kd, tf=tf, u_max=u_max, dt=dt),
                       ("kp", "ki", "kd", "tf", "u_max", "dt"))
    if exc is not None:
        return
    k = blk.kernel
    e = np.asarray(e)
    with np.errstate(over="ignore"):  # kp * e may overflow for kp ~ 1e308: the clip must still bound it
        raw = k.kp * e + k.kd * e / k.tf  # state 0: integral 0, filter state 0 -> D = e / tf
        expect = np.clip(raw, -k.u_max, k.u_max)
    out = k.output(0, np.zeros(6), e) if np.all(np.isfinite(raw)) else None
    if out is not None:
        np.testing.assert_allclose(out, expect, rtol=1e-12, atol=0)
        assert np.all(np.abs(out) <= k.u_max)


@FAST
@given(limit=st.one_of(st.just(np.inf), vec3), dt=st.one_of(st.just(0), junk), u=q_moderate)
def test_torque_saturation_right_answer_or_refusal(limit, dt, u):
    blk, exc = outcome(lambda: sc.controllers.torque_saturation(limit, dt=dt), ("limit", "dt"))
    if exc is None:
        lim = blk.kernel.limit
        assert lim.shape == (3,) and np.all(lim > 0) and not np.any(np.isnan(lim))
        out = blk.kernel.output(0, [], np.asarray(u))
        np.testing.assert_array_equal(out, np.minimum(np.maximum(u, -lim), lim))


@FAST
@given(dt=junk, substeps=st.one_of(st.none(), st.integers(-2, 5), junk))
def test_spherical_motor_dt_and_substeps(dt, substeps):
    blk, exc = outcome(lambda: sc.spherical_motor(dt=dt, substeps=substeps), ("dt", "substeps"))
    if exc is None:
        assert blk.kernel.dt >= 0 and np.isfinite(blk.kernel.dt) and blk.kernel.substeps >= 1


@FAST
@given(radius=junk, period=junk, dt=st.one_of(st.just(1e-3), junk), t=st.lists(st.floats(0, 10), min_size=1, max_size=4))
def test_circle_reference_right_answer_or_refusal(radius, period, dt, t):
    ref, exc = outcome(lambda: sc.references.circle(radius, period, dt=dt), ("radius", "period", "dt"))
    if exc is None:
        y = ref.kernel.evaluate(np.asarray(t)) if hasattr(ref.kernel, "evaluate") else None
        if y is not None:
            assert_finite(y)


# ---------------------------------------------------------------- fuzzy systems

PAPER = sc.fuzzy.paper_fis()


@FAST
@given(e=st.one_of(any_floats, st.lists(any_floats, min_size=1, max_size=3), junk),
       edot=st.one_of(any_floats, junk))
def test_paper_fis_in_range_or_refused(e, edot):
    out, exc = outcome(lambda: PAPER(e, edot), ("e", "edot", "input"))
    if exc is None:
        assert_finite(out)
        lo, hi = PAPER.output_range
        assert np.all((np.asarray(out) >= lo - 1e-12) & (np.asarray(out) <= hi + 1e-12))


@FAST
@given(a0=any_floats, width=st.one_of(st.floats(1e-300, 1e300), any_floats), n=st.integers(2, 5),
       values=st.lists(st.floats(-1e6, 1e6), min_size=4, max_size=25))
@example(a0=-1e308, width=2e308, n=3, values=[0.0, 1.0, 2.0, 3.0])  # span overflows float64: NaN today
@example(a0=0.0, width=2e-310, n=3, values=[0.0, 1.0, 2.0, 3.0])  # subnormal spacing: NaN today
def test_lookup_fis_returns_its_nodes_or_refuses(a0, width, n, values):
    with np.errstate(all="ignore"):
        ax = a0 + width * np.linspace(0.0, 1.0, n)
    vals = np.resize(np.array(values), (n, n))
    lut, exc = outcome(lambda: sc.fuzzy.LookupFIS([ax, ax], vals, ["x", "y"], "z"), ("axis", "values", "range"))
    if exc is None:
        got = lut(ax[:, None], ax[None, :])
        np.testing.assert_allclose(got, vals, rtol=1e-9, atol=1e-9 * (1 + np.max(np.abs(vals))))


PAPER_TEXT = sc.fuzzy.write_fis(PAPER)


@FAST
@given(line=st.integers(0, len(PAPER_TEXT.splitlines()) - 1),
       junk_text=st.one_of(st.sampled_from(["Range=[0 abc]", "NumMFs=abc", "1 1.5, 1 (1) : 1", "MF1='x':'trimf',[1 2]",
                                            "Range=[1e160 1e161]", "", "[Input9]", "NumRules=-1"]),
                           st.text(max_size=12)))
def test_read_fis_mutation_returns_a_fis_or_a_clear_refusal(line, junk_text):
    lines = PAPER_TEXT.splitlines()
    lines[line] = junk_text
    fis, exc = outcome(lambda: sc.fuzzy.read_fis("\n".join(lines)))
    if exc is None:
        out = fis(0.1, 0.2)
        assert_finite(out)


@FAST
@given(line=st.integers(0, len(PAPER_TEXT.splitlines()) - 1),
       junk_text=st.sampled_from(["Range=[0 abc]", "NumMFs=abc", "MF1='x':'trimf',[1 2]"]))
@example(line=12, junk_text="NumMFs=abc")
def test_read_fis_errors_name_the_line(line, junk_text):
    lines = PAPER_TEXT.splitlines()
    lines[line] = junk_text
    fis, exc = outcome(lambda: sc.fuzzy.read_fis("\n".join(lines)))
    if exc is not None:
        assert "line" in str(exc)
