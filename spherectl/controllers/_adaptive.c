/* Adaptive fuzzy switching block in C, as the numba twins adaptive_output / adaptive_update of
 * spherectl.controllers._twin_model: zeta_s(S) from stacked piecewise-linear membership tables,
 * tau_sw_j = theta_s_j . zeta_s_j + Kv_j S_j, theta_s' = gamma S zeta_s - sigma (theta_s - theta0)
 * (forward Euler, clipped). */

SC_FN sc_real sc_pwl_value(sc_real x, sc_arr XS, sc_arr SA, sc_arr SB, sc_arr JX, sc_arr JV, int64_t m)
{
    int64_t nk = XS.n1, j = 0, i;
    sc_real v;
    for (i = 0; i < nk; i++)
        if (x >= XS.d[m * XS.n1 + i])
            j++;
    v = SA.d[m * SA.n1 + j] + SB.d[m * SB.n1 + j] * x;
    for (i = 0; i < JX.n1; i++)
        if (JX.d[m * JX.n1 + i] == x && JV.d[m * JV.n1 + i] > v)
            v = JV.d[m * JV.n1 + i];
    return v;
}

SC_FN void sc_asw_zeta(sc_real s, sc_real S_max, sc_arr XS, sc_arr SA, sc_arr SB, sc_arr JX, sc_arr JV, sc_real *mu)
{
    sc_real c = sc_min(sc_max(s / S_max, R(-1.0)), R(1.0)), tot = R(0.0);
    int64_t M = XS.n0, m;
    for (m = 0; m < M; m++) {
        mu[m] = sc_pwl_value(c, XS, SA, SB, JX, JV, m);
        tot += mu[m];
    }
    for (m = 0; m < M; m++)
        mu[m] = mu[m] / tot;
}

SC_FN void sc_adaptive_output(double t, const sc_real *x, const sc_real *u, sc_real *y, sc_arr S_max, sc_arr gamma,
                              sc_arr Kv, sc_arr theta0, sc_arr sigma, sc_real lo, sc_real hi, sc_real dt, sc_arr XS, sc_arr SA, sc_arr SB,
                              sc_arr JX, sc_arr JV, sc_buf mu)
{
    int64_t M = XS.n0, m;
    int j;
    (void)t; (void)gamma; (void)theta0; (void)sigma; (void)lo; (void)hi; (void)dt;
    for (j = 0; j < 3; j++) {
        sc_real acc = R(0.0);
        sc_asw_zeta(u[j], S_max.d[j], XS, SA, SB, JX, JV, mu.d);
        for (m = 0; m < M; m++)
            acc += x[j * M + m] * mu.d[m];
        y[j] = acc + Kv.d[j] * u[j];
    }
}

SC_FN int sc_adaptive_update(double t, const sc_real *x, const sc_real *u, sc_real *xn, sc_arr S_max, sc_arr gamma,
                             sc_arr Kv, sc_arr theta0, sc_arr sigma, sc_real lo, sc_real hi, sc_real dt, sc_arr XS, sc_arr SA, sc_arr SB,
                             sc_arr JX, sc_arr JV, sc_buf mu)
{
    int64_t M = XS.n0, m;
    int j;
    (void)t; (void)Kv;
    for (j = 0; j < 3; j++) {
        sc_real g;
        sc_asw_zeta(u[j], S_max.d[j], XS, SA, SB, JX, JV, mu.d);
        g = gamma.d[j] * u[j];
        for (m = 0; m < M; m++) {
            sc_real th = x[j * M + m];
            sc_real v = th + dt * (g * mu.d[m] - sigma.d[j] * (th - theta0.d[j * theta0.n1 + m]));
            xn[j * M + m] = sc_min(sc_max(v, lo), hi);
        }
    }
    return 0;
}
