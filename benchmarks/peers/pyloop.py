"""The benchmark loops' math in plain Python floats (same operations, same order as spherectl's kernels).

Every number is read from a spherectl loop (its blocks' kernels), so a peer
built from these pieces simulates the same loop; trajectories agree with
spherectl to rounding (checked by the benchmarks, <= 1e-12).
"""
from __future__ import annotations

import math

import numpy as np

from spherectl.motor.params import coefficients
from spherectl.sim import FusedLoop


class LoopMath:
    """Reference, controller and plant of a ``smc-bl`` or ``proposed`` loop as float functions.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        A sampled spherectl loop (circle reference, preset controller, ideal
        actuator, plant without disturbance input).
    """

    def __init__(self, loop):
        fl = FusedLoop(loop)
        k = {n: fl.kernels[fl.block_index(n)] for n in fl.names}
        self.fl = fl
        self.dt = fl.dt
        ref = k["reference"]
        self.r, self.w, self.spin, self.ph = (float(ref.radius), float(ref.omega), float(ref.spin_rate),
                                              float(ref.phase))
        self.s_r, self.c_r = math.sin(self.r), math.cos(self.r)
        m = k["motor"]
        Ia, Ip, fr, mgl = coefficients(m.params)
        self.Ia, self.Ip, self.fr, self.mgl = float(Ia), float(Ip), [float(v) for v in fr], float(mgl)
        self.h = m.dt / m.substeps
        self.nsub = m.substeps
        self.tol = m.tol
        self.lam = [float(v) for v in k["surface"].lam]
        sw = k["switching"]
        self.law = sw.law
        self.K, self.phi, self.Kv = ([float(v) for v in a] for a in (sw.K, sw.phi, sw.Kv))
        self.proposed = "edot_filter" in k
        if self.proposed:
            f = k["edot_filter"]
            self.tau_f = float(f.tau_f)
            self.a = float(np.exp(-f.dt / f.tau_f))
            eq = k["equivalent"]
            self.fis = eq.fis
            self.k_e, self.k_d, self.k_u = ([float(v) for v in a] for a in (eq.k_e, eq.k_d, eq.k_u))
            (self.e_lo, self.e_hi), (self.d_lo, self.d_hi) = eq.fis.input_ranges
            # which error rate each block reads (the preset's fis_edot / switch_edot): the measured
            # qd_dot - qdot ("edot") or the filtered derivative ("edot_f", through S_f)
            inputs = {s.name: list(s.input_labels) for s in loop.syslist}
            self.fis_filtered = "edot_f[0]" in inputs["equivalent"]
            self.switch_filtered = "S_f[0]" in inputs["switching"]
        else:
            eq = k["equivalent"]
            Ia_n, Ip_n, fr_n, mgl_n = coefficients(eq.params)
            self.nom = (float(Ia_n), float(Ip_n), [float(v) for v in fr_n], float(mgl_n))
            self.kp, self.kd = [float(v) for v in eq.kp], [float(v) for v in eq.kd]
        xs = {n: fl.xs[fl.block_index(n)] for n in fl.names}
        self.plant_slice = xs["motor"]
        self.filter_slice = xs.get("edot_filter")

    # ---------------------------------------------------------------- reference
    def reference(self, t):
        """``(qd, qd_dot, qd_ddot)`` of the circle at ``t`` (9 floats)."""
        w, s, c = self.w, self.s_r, self.c_r
        th = w * t + self.ph
        sth, cth = math.sin(th), math.cos(th)
        E = 1.0 - (s * cth) ** 2
        rE = math.sqrt(E)
        return (math.atan2(-s * sth, c), math.asin(s * cth), self.spin * t,
                -w * s * c * cth / E, -w * s * sth / rE, self.spin + 0.0,
                w ** 2 * s * c * sth * (1.0 + (s * cth) ** 2) / E ** 2, -(w ** 2) * s * c ** 2 * cth / (E * rE), 0.0)

    # ---------------------------------------------------------------- controllers
    def _switch(self, S, i):
        if self.law == "sign":
            psi = 1.0 if S > 0 else (-1.0 if S < 0 else 0.0)
        elif self.law == "sat":
            v = S / self.phi[i]
            psi = -1.0 if v < -1.0 else (1.0 if v > 1.0 else v)
        else:
            psi = math.tanh(S / self.phi[i])
        return self.K[i] * psi + self.Kv[i] * S

    def control(self, ref, x, xf=None):
        """Torque command from the reference values, the plant state ``x`` (6) and the filter state ``xf`` (3)."""
        if self.proposed:
            return self._proposed(ref, x, xf)
        return self._smc(ref, x)

    def _smc(self, ref, x):
        e = [ref[i] - x[i] for i in range(3)]
        ed = [ref[3 + i] - x[3 + i] for i in range(3)]
        S = [ed[i] + self.lam[i] * e[i] for i in range(3)]
        Ia, Ip, fr, mgl = self.nom
        a0, a1, a2 = (ref[6 + i] + self.kd[i] * ed[i] + self.kp[i] * e[i] for i in range(3))
        sb, cb = math.sin(x[1]), math.cos(x[1])
        H00 = Ia * cb ** 2 + Ip * sb ** 2
        H02 = Ip * sb
        v0, v1, v2 = x[3], x[4], x[5]
        sbcb = sb * cb
        b0 = 2.0 * (Ip - Ia) * sbcb * v0 * v1 + Ip * cb * v1 * v2
        b1 = (Ia - Ip) * sbcb * v0 * v0 - Ip * cb * v0 * v2
        b2 = Ip * cb * v0 * v1
        if mgl != 0.0:
            b0 -= mgl * math.sin(x[0]) * cb
            b1 -= mgl * math.cos(x[0]) * sb
        if any(fr):
            b0 += fr[0] * v0
            b1 += fr[1] * v1
            b2 += fr[2] * v2
        eq = ((H00 * a0 + 0.0 * a1 + H02 * a2) + b0, (0.0 * a0 + Ia * a1 + 0.0 * a2) + b1,
              (H02 * a0 + 0.0 * a1 + Ip * a2) + b2)
        return [eq[i] + self._switch(S[i], i) for i in range(3)]

    def _proposed(self, ref, x, xf):
        e = [ref[i] - x[i] for i in range(3)]
        ed_f = [(e[i] - xf[i]) / self.tau_f for i in range(3)]      # s/(tau_f s + 1) e
        ed_m = [ref[3 + i] - x[3 + i] for i in range(3)]            # qd_dot - qdot
        ed_fis = ed_f if self.fis_filtered else ed_m
        ed_sw = ed_f if self.switch_filtered else ed_m
        S = [ed_sw[i] + self.lam[i] * e[i] for i in range(3)]
        tau = []
        for i in range(3):
            v0 = min(max(self.k_e[i] * e[i], self.e_lo), self.e_hi)
            v1 = min(max(self.k_d[i] * ed_fis[i], self.d_lo), self.d_hi)
            tau.append(self.k_u[i] * self.fis(v0, v1) + self._switch(S[i], i))
        return tau

    def filter_next(self, ref, x, xf):
        """Next derivative-filter state (``proposed``)."""
        a = self.a
        return [a * xf[i] + (1.0 - a) * (ref[i] - x[i]) for i in range(3)]

    # ---------------------------------------------------------------- plant
    def _acc(self, q0, q1, v0, v1, v2, t0, t1, t2):
        Ia, Ip, mgl = self.Ia, self.Ip, self.mgl
        f0, f1, f2 = self.fr
        sb = math.sin(q1)
        cb = math.cos(q1)
        sbcb = sb * cb
        b0 = 2.0 * (Ip - Ia) * sbcb * v0 * v1 + Ip * cb * v1 * v2
        b1 = (Ia - Ip) * sbcb * v0 * v0 - Ip * cb * v0 * v2
        b2 = Ip * cb * v0 * v1
        if mgl != 0.0:
            b0 -= mgl * math.sin(q0) * cb
            b1 -= mgl * math.cos(q0) * sb
        b0 += f0 * v0
        b1 += f1 * v1
        b2 += f2 * v2
        r0, r1, r2 = t0 - b0, t1 - b1, t2 - b2
        add = (r0 - sb * r2) / (Ia * cb * cb)
        if abs(cb) < self.tol:
            raise ValueError("singular orientation")
        return add, r1 / Ia, r2 / Ip - sb * add

    def plant_next(self, x, tau):
        """One zero-order-hold RK4 step of the rotor (``substeps`` RK4 steps of ``dt / substeps``)."""
        h = self.h
        hh, h6 = 0.5 * h, h / 6.0
        y0, y1, y2, y3, y4, y5 = x
        t0, t1, t2 = tau
        acc = self._acc
        for _ in range(self.nsub):
            k13, k14, k15 = acc(y0, y1, y3, y4, y5, t0, t1, t2)
            k10, k11, k12 = y3, y4, y5
            z0, z1, _, z3, z4, z5 = (y0 + hh * k10, y1 + hh * k11, y2 + hh * k12, y3 + hh * k13, y4 + hh * k14,
                                      y5 + hh * k15)
            k20, k21, k22 = z3, z4, z5
            k23, k24, k25 = acc(z0, z1, z3, z4, z5, t0, t1, t2)
            z0, z1, _, z3, z4, z5 = (y0 + hh * k20, y1 + hh * k21, y2 + hh * k22, y3 + hh * k23, y4 + hh * k24,
                                      y5 + hh * k25)
            k30, k31, k32 = z3, z4, z5
            k33, k34, k35 = acc(z0, z1, z3, z4, z5, t0, t1, t2)
            z0, z1, _, z3, z4, z5 = (y0 + h * k30, y1 + h * k31, y2 + h * k32, y3 + h * k33, y4 + h * k34,
                                      y5 + h * k35)
            k40, k41, k42 = z3, z4, z5
            k43, k44, k45 = acc(z0, z1, z3, z4, z5, t0, t1, t2)
            y0 = y0 + h6 * (k10 + 2.0 * k20 + 2.0 * k30 + k40)
            y1 = y1 + h6 * (k11 + 2.0 * k21 + 2.0 * k31 + k41)
            y2 = y2 + h6 * (k12 + 2.0 * k22 + 2.0 * k32 + k42)
            y3 = y3 + h6 * (k13 + 2.0 * k23 + 2.0 * k33 + k43)
            y4 = y4 + h6 * (k14 + 2.0 * k24 + 2.0 * k34 + k44)
            y5 = y5 + h6 * (k15 + 2.0 * k25 + 2.0 * k35 + k45)
        return [y0, y1, y2, y3, y4, y5]

    def split_state(self, x0):
        """``(plant state (6), filter state (3) or None)`` from a spherectl loop state vector."""
        x0 = np.asarray(x0, float)
        xp = [float(v) for v in x0[self.plant_slice]]
        xf = [float(v) for v in x0[self.filter_slice]] if self.filter_slice is not None else None
        return xp, xf


def run_python(lm, nt, x0):
    """The loop as a plain Python loop of floats; returns the plant states ``(nt, 6)``."""
    xp, xf = lm.split_state(x0)
    out = np.empty((nt, 6))
    dt = lm.dt
    for k in range(nt):
        t = k * dt
        out[k] = xp
        if k + 1 == nt:
            break
        ref = lm.reference(t)
        tau = lm.control(ref, xp, xf)
        if xf is not None:
            xf = lm.filter_next(ref, xp, xf)
        xp = lm.plant_next(xp, tau)
    return out
