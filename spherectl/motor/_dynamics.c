/* Rotor dynamics and the plant's sampled step in C: the one C copy of spherectl.motor._numba_dynamics
 * (bias, forward, inverse, zoh_row) and of the plant twin (spherectl.motor._twin_plant).
 * Same operations in the same order as the NumPy and numba kernels (compile without -ffast-math and
 * with -ffp-contract=off), so results agree with them to the rounding of sin/cos. */

SC_FN void sc_bias(sc_real q0, sc_real sb, sc_real cb, sc_real v0, sc_real v1, sc_real v2, sc_real Ia, sc_real Ip,
                   sc_real f0, sc_real f1, sc_real f2, sc_real mgl, sc_real *b)
{
    sc_real sbcb = sb * cb;
    sc_real b0 = R(2.0) * (Ip - Ia) * sbcb * v0 * v1 + Ip * cb * v1 * v2;
    sc_real b1 = (Ia - Ip) * sbcb * v0 * v0 - Ip * cb * v0 * v2;
    sc_real b2 = Ip * cb * v0 * v1;
    if (mgl != R(0.0)) {
        sc_real sa = SC_SIN(q0), ca = SC_COS(q0);
        b0 -= mgl * sa * cb;
        b1 -= mgl * ca * sb;
    }
    if (f0 != R(0.0) || f1 != R(0.0) || f2 != R(0.0)) {
        b0 += f0 * v0;
        b1 += f1 * v1;
        b2 += f2 * v2;
    }
    b[0] = b0; b[1] = b1; b[2] = b2;
}

/* qddot = H^-1 (tau - N) of one row into a[0..2]; returns |cos beta|. */
SC_FN sc_real sc_forward(sc_real q0, sc_real q1, sc_real v0, sc_real v1, sc_real v2, sc_real t0, sc_real t1,
                         sc_real t2, sc_real Ia, sc_real Ip, sc_real f0, sc_real f1, sc_real f2, sc_real mgl,
                         sc_real *a)
{
    sc_real sb = SC_SIN(q1), cb = SC_COS(q1), b[3], add;
    sc_bias(q0, sb, cb, v0, v1, v2, Ia, Ip, f0, f1, f2, mgl, b);
    add = ((t0 - b[0]) - sb * (t2 - b[2])) / (Ia * cb * cb);
    a[0] = add;
    a[1] = (t1 - b[1]) / Ia;
    a[2] = (t2 - b[2]) / Ip - sb * add;
    return SC_FABS(cb);
}

/* tau = H(q) a + N(q, qdot) of one row into tau[0..2] (the matrix product in the NumPy kernel's order). */
SC_FN void sc_inverse(sc_real q0, sc_real q1, sc_real v0, sc_real v1, sc_real v2, sc_real a0, sc_real a1, sc_real a2,
                      sc_real Ia, sc_real Ip, sc_real f0, sc_real f1, sc_real f2, sc_real mgl, sc_real *tau)
{
    sc_real sb = SC_SIN(q1), cb = SC_COS(q1), b[3];
    sc_real H00 = Ia * (cb * cb) + Ip * (sb * sb), H02 = Ip * sb;
    sc_bias(q0, sb, cb, v0, v1, v2, Ia, Ip, f0, f1, f2, mgl, b);
    tau[0] = (H00 * a0 + R(0.0) * a1 + H02 * a2) + b[0];
    tau[1] = (R(0.0) * a0 + Ia * a1 + R(0.0) * a2) + b[1];
    tau[2] = (H02 * a0 + R(0.0) * a1 + Ip * a2) + b[2];
}

/* An RK4 stage at z = y + c d: k[0..2] = z_qdot, k[3..5] = qddot(z); returns |cos beta| there. */
SC_FN sc_real sc_stage(const sc_real *y, sc_real c, sc_real d0, sc_real d1, sc_real d3, sc_real d4, sc_real d5,
                       const sc_real *tq, sc_real Ia, sc_real Ip, const sc_real *fr, sc_real mgl, sc_real *k)
{
    k[0] = y[3] + c * d3;
    k[1] = y[4] + c * d4;
    k[2] = y[5] + c * d5;
    return sc_forward(y[0] + c * d0, y[1] + c * d1, k[0], k[1], k[2], tq[0], tq[1], tq[2], Ia, Ip, fr[0], fr[1],
                      fr[2], mgl, k + 3);
}

SC_FN sc_real sc_rk4_sum(sc_real y, sc_real h6, sc_real k1, sc_real k2, sc_real k3, sc_real k4)
{
    return y + h6 * (k1 + R(2.0) * k2 + R(2.0) * k3 + k4);
}

/* One zero-order-hold step: nsub classical RK4 steps of length h, torque tq held; y[0..5] updated in place.
 * Returns 1 when |cos beta| < tol at some stage. */
SC_FN int sc_zoh_row(sc_real *y, const sc_real *tq, sc_real Ia, sc_real Ip, const sc_real *fr, sc_real mgl,
                     sc_real h, int64_t nsub, sc_real tol)
{
    sc_real hh = R(0.5) * h, h6 = h / R(6.0), k1[3], k2[6], k3[6], k4[6], n[6];
    int flag = 0, i;
    int64_t s;
    for (s = 0; s < nsub; s++) {
        sc_real cb1 = sc_forward(y[0], y[1], y[3], y[4], y[5], tq[0], tq[1], tq[2], Ia, Ip, fr[0], fr[1], fr[2],
                                 mgl, k1);
        sc_real cb2 = sc_stage(y, hh, y[3], y[4], k1[0], k1[1], k1[2], tq, Ia, Ip, fr, mgl, k2);
        sc_real cb3 = sc_stage(y, hh, k2[0], k2[1], k2[3], k2[4], k2[5], tq, Ia, Ip, fr, mgl, k3);
        sc_real cb4 = sc_stage(y, h, k3[0], k3[1], k3[3], k3[4], k3[5], tq, Ia, Ip, fr, mgl, k4);
        flag |= cb1 < tol || cb2 < tol || cb3 < tol || cb4 < tol;
        n[0] = sc_rk4_sum(y[0], h6, y[3], k2[0], k3[0], k4[0]);
        n[1] = sc_rk4_sum(y[1], h6, y[4], k2[1], k3[1], k4[1]);
        n[2] = sc_rk4_sum(y[2], h6, y[5], k2[2], k3[2], k4[2]);
        n[3] = sc_rk4_sum(y[3], h6, k1[0], k2[3], k3[3], k4[3]);
        n[4] = sc_rk4_sum(y[4], h6, k1[1], k2[4], k3[4], k4[4]);
        n[5] = sc_rk4_sum(y[5], h6, k1[2], k2[5], k3[5], k4[5]);
        for (i = 0; i < 6; i++)
            y[i] = n[i];
    }
    return flag;
}

/* ---- the plant twin: output (q, qdot), sampled update, health check */

SC_FN void sc_motor_output(double t, const sc_real *x, const sc_real *u, sc_real *y, sc_real Ia, sc_real Ip,
                           sc_arr fr, sc_real mgl, sc_real h, int64_t nsub, sc_real tol)
{
    int i;
    (void)t; (void)u; (void)Ia; (void)Ip; (void)fr; (void)mgl; (void)h; (void)nsub; (void)tol;
    for (i = 0; i < 6; i++)
        y[i] = x[i];
}

SC_FN int sc_motor_update(double t, const sc_real *x, const sc_real *u, sc_real *xn, sc_real Ia, sc_real Ip,
                          sc_arr fr, sc_real mgl, sc_real h, int64_t nsub, sc_real tol)
{
    (void)t;
    memcpy(xn, x, 6 * sizeof(sc_real));
    return sc_zoh_row(xn, u, Ia, Ip, fr.d, mgl, h, nsub, tol);
}

SC_FN int sc_motor_update_dist(double t, const sc_real *x, const sc_real *u, sc_real *xn, sc_real Ia, sc_real Ip,
                               sc_arr fr, sc_real mgl, sc_real h, int64_t nsub, sc_real tol)
{
    sc_real tq[3];
    (void)t;
    tq[0] = u[0] + u[3]; tq[1] = u[1] + u[4]; tq[2] = u[2] + u[5];
    memcpy(xn, x, 6 * sizeof(sc_real));
    return sc_zoh_row(xn, tq, Ia, Ip, fr.d, mgl, h, nsub, tol);
}

/* 2: a rate above qdot_max; 3: |cos beta| < cos_margin; 5: an angle above SC_Q_MAX; 0: fine. */
SC_FN int sc_motor_check(const sc_real *x, sc_real qdot_max, sc_real cos_margin)
{
    sc_real m = R(0.0);
    int i;
    for (i = 3; i < 6; i++) {
        sc_real a = SC_FABS(x[i]);
        if (a > m)
            m = a;
    }
    if (m > qdot_max)
        return 2;
    if (SC_FABS(SC_COS(x[1])) < cos_margin)
        return 3;
    if (SC_FABS(x[0]) > SC_Q_MAX || SC_FABS(x[1]) > SC_Q_MAX || SC_FABS(x[2]) > SC_Q_MAX)
        return 5;
    return 0;
}
