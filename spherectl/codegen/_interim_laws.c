/* INTERIM: elementwise blocks written by hand until their law declarations (issue 22) land;
 * then spherectl.codegen generates them from the law AST and this file goes. */

SC_FN void sc_error_output_measured(double t, const sc_real *x, const sc_real *u, sc_real *y)
{
    int i;
    (void)t; (void)x;
    for (i = 0; i < 3; i++) {
        y[i] = u[i] - u[6 + i];
        y[3 + i] = u[3 + i] - u[9 + i];
    }
}

SC_FN void sc_error_output(double t, const sc_real *x, const sc_real *u, sc_real *y)
{
    int i;
    (void)t; (void)x;
    for (i = 0; i < 3; i++)
        y[i] = u[i] - u[3 + i];
}

SC_FN void sc_filter_output(double t, const sc_real *x, const sc_real *u, sc_real *y, sc_real tau_f, sc_real a)
{
    int i;
    (void)t; (void)a;
    for (i = 0; i < 3; i++)
        y[i] = (u[i] - x[i]) / tau_f;
}

SC_FN int sc_filter_update(double t, const sc_real *x, const sc_real *u, sc_real *xn, sc_real tau_f, sc_real a)
{
    int i;
    (void)t; (void)tau_f;
    for (i = 0; i < 3; i++)
        xn[i] = a * x[i] + (R(1.0) - a) * u[i];
    return 0;
}

SC_FN void sc_surface_output(double t, const sc_real *x, const sc_real *u, sc_real *y, sc_arr lam)
{
    int i;
    (void)t; (void)x;
    for (i = 0; i < 3; i++)
        y[i] = u[3 + i] + lam.d[i] * u[i];
}

SC_FN void sc_switching_sign(double t, const sc_real *x, const sc_real *u, sc_real *y, sc_arr K, sc_arr phi, sc_arr Kv)
{
    int i;
    (void)t; (void)x; (void)phi;
    for (i = 0; i < 3; i++)
        y[i] = K.d[i] * sc_sign(u[i]) + Kv.d[i] * u[i];
}

SC_FN void sc_switching_sat(double t, const sc_real *x, const sc_real *u, sc_real *y, sc_arr K, sc_arr phi, sc_arr Kv)
{
    int i;
    (void)t; (void)x;
    for (i = 0; i < 3; i++) {
        sc_real s = u[i], v = s / phi.d[i];
        sc_real psi = v < R(-1.0) ? R(-1.0) : (v > R(1.0) ? R(1.0) : v);
        y[i] = K.d[i] * psi + Kv.d[i] * s;
    }
}

SC_FN void sc_switching_tanh(double t, const sc_real *x, const sc_real *u, sc_real *y, sc_arr K, sc_arr phi, sc_arr Kv)
{
    int i;
    (void)t; (void)x;
    for (i = 0; i < 3; i++)
        y[i] = K.d[i] * SC_TANH(u[i] / phi.d[i]) + Kv.d[i] * u[i];
}

SC_FN sc_real sc_pid_raw(const sc_real *x, sc_real e, sc_arr kp, sc_arr ki, sc_arr kd, sc_real tf, int i)
{
    return kp.d[i] * e + ki.d[i] * x[i] + kd.d[i] * ((e - x[3 + i]) / tf);
}

SC_FN void sc_pid_output(double t, const sc_real *x, const sc_real *u, sc_real *y, sc_arr kp, sc_arr ki, sc_arr kd,
                         sc_real tf, sc_arr u_max, sc_real a, sc_real dt)
{
    int i;
    (void)t; (void)a; (void)dt;
    for (i = 0; i < 3; i++) {
        sc_real v = sc_pid_raw(x, u[i], kp, ki, kd, tf, i);
        y[i] = v < -u_max.d[i] ? -u_max.d[i] : (v > u_max.d[i] ? u_max.d[i] : v);
    }
}

SC_FN int sc_pid_update(double t, const sc_real *x, const sc_real *u, sc_real *xn, sc_arr kp, sc_arr ki, sc_arr kd,
                        sc_real tf, sc_arr u_max, sc_real a, sc_real dt)
{
    int i;
    (void)t;
    for (i = 0; i < 3; i++) {
        sc_real e = u[i], v = sc_pid_raw(x, e, kp, ki, kd, tf, i);
        sc_real sv = v > R(0.0) ? R(1.0) : (v < R(0.0) ? R(-1.0) : R(0.0));
        sc_real se = e > R(0.0) ? R(1.0) : (e < R(0.0) ? R(-1.0) : R(0.0));
        sc_real ei = (SC_FABS(v) >= u_max.d[i] && sv == se) ? R(0.0) : e;
        xn[3 + i] = a * x[3 + i] + (R(1.0) - a) * e;
        xn[i] = x[i] + dt * ei;
    }
    return 0;
}

SC_FN void sc_sum_output(double t, const sc_real *x, const sc_real *u, sc_real *y, int64_t n)
{
    int i;
    int64_t k;
    (void)t; (void)x;
    for (i = 0; i < 3; i++) {
        sc_real acc = u[i];
        for (k = 1; k < n; k++)
            acc += u[3 * k + i];
        y[i] = acc;
    }
}

SC_FN void sc_saturation_output(double t, const sc_real *x, const sc_real *u, sc_real *y, sc_arr lim)
{
    int i;
    (void)t; (void)x;
    for (i = 0; i < 3; i++) {
        sc_real v = u[i];
        y[i] = v < -lim.d[i] ? -lim.d[i] : (v > lim.d[i] ? lim.d[i] : v);
    }
}

SC_FN void sc_zero_output(double t, const sc_real *x, const sc_real *u, sc_real *y)
{
    int i;
    (void)t; (void)x; (void)u;
    for (i = 0; i < 3; i++)
        y[i] = R(0.0);
}

SC_FN void sc_super_twisting_output(double t, const sc_real *x, const sc_real *u, sc_real *y, sc_arr k1, sc_arr k2,
                                    sc_arr Kv, sc_real dt)
{
    int i;
    (void)t; (void)k2; (void)dt;
    for (i = 0; i < 3; i++) {
        sc_real s = u[i];
        y[i] = k1.d[i] * SC_SQRT(SC_FABS(s)) * sc_sign(s) + x[i] + Kv.d[i] * s;
    }
}

SC_FN int sc_super_twisting_update(double t, const sc_real *x, const sc_real *u, sc_real *xn, sc_arr k1, sc_arr k2,
                                   sc_arr Kv, sc_real dt)
{
    int i;
    (void)t; (void)k1; (void)Kv;
    for (i = 0; i < 3; i++)
        xn[i] = x[i] + dt * (k2.d[i] * sc_sign(u[i]));
    return 0;
}
