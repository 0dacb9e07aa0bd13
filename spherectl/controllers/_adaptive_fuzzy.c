/* Adaptive fuzzy equivalent block in C, as the numba twin spherectl.controllers._twin_adaptive_fuzzy:
 * zeta = normalised min-rule strengths of the triangular e x edot grid (the sum in NumPy's pairwise
 * order), tau_eq_j = theta_j . zeta_j, and the projected forward-Euler adaptation of theta. */

SC_FN sc_real sc_leaf_sum(const sc_real *a, int64_t start, int64_t n)
{
    sc_real res, r0, r1, r2, r3, r4, r5, r6, r7;
    int64_t i;
    if (n < 8) {
        res = R(0.0);
        for (i = start; i < start + n; i++)
            res += a[i];
        return res;
    }
    r0 = a[start]; r1 = a[start + 1]; r2 = a[start + 2]; r3 = a[start + 3];
    r4 = a[start + 4]; r5 = a[start + 5]; r6 = a[start + 6]; r7 = a[start + 7];
    i = 8;
    while (i < n - n % 8) {
        const sc_real *p = a + start + i;
        r0 += p[0]; r1 += p[1]; r2 += p[2]; r3 += p[3];
        r4 += p[4]; r5 += p[5]; r6 += p[6]; r7 += p[7];
        i += 8;
    }
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7));
    while (i < n) {
        res += a[start + i];
        i++;
    }
    return res;
}

/* a[start:start + n].sum() in NumPy's pairwise order. */
SC_FN sc_real sc_pairwise_sum(const sc_real *a, int64_t start, int64_t n)
{
    int64_t h;
    if (n <= 128)
        return sc_leaf_sum(a, start, n);
    h = n / 2;
    h -= h % 8;
    return sc_pairwise_sum(a, start, h) + sc_pairwise_sum(a, start + h, n - h);
}

SC_FN sc_real sc_triangle_value(sc_real x, sc_real a, sc_real b, sc_real c)
{
    sc_real lft = (x - a) / (b - a), rgt = (c - x) / (c - b);
    sc_real m = lft < rgt ? lft : rgt;
    return m > R(0.0) ? m : R(0.0);
}

SC_FN void sc_afz_zeta(int j, const sc_real *u, sc_arr k_e, sc_arr k_d, sc_arr TE, sc_arr TD, sc_arr er,
                       sc_arr dr, sc_real *mu_e, sc_real *mu_d, sc_real *w)
{
    sc_real xe = sc_min(sc_max(k_e.d[j] * u[j], er.d[0]), er.d[1]);
    sc_real xd = sc_min(sc_max(k_d.d[j] * u[3 + j], dr.d[0]), dr.d[1]);
    int64_t Re = TE.n0, Rd = TD.n0, i, k, r, Rn = Re * Rd;
    sc_real tot;
    for (i = 0; i < Re; i++)
        mu_e[i] = sc_triangle_value(xe, TE.d[i * TE.n1], TE.d[i * TE.n1 + 1], TE.d[i * TE.n1 + 2]);
    for (k = 0; k < Rd; k++)
        mu_d[k] = sc_triangle_value(xd, TD.d[k * TD.n1], TD.d[k * TD.n1 + 1], TD.d[k * TD.n1 + 2]);
    for (i = 0; i < Re; i++)
        for (k = 0; k < Rd; k++)
            w[i * Rd + k] = mu_e[i] < mu_d[k] ? mu_e[i] : mu_d[k];
    tot = sc_pairwise_sum(w, 0, Rn);
    for (r = 0; r < Rn; r++)
        w[r] = w[r] / tot;
}

SC_FN void sc_adaptive_fuzzy_output(double t, const sc_real *x, const sc_real *u, sc_real *y, sc_arr TE, sc_arr TD,
                                    sc_arr er, sc_arr dr, sc_arr k_e, sc_arr k_d, sc_arr gamma, sc_arr theta0,
                                    sc_arr lo, sc_arr hi, sc_arr sigma, sc_arr dead_zone, sc_real dt, sc_buf mu_e,
                                    sc_buf mu_d, sc_buf w)
{
    int64_t Rn = w.n0, r;
    int j;
    (void)t; (void)gamma; (void)theta0; (void)lo; (void)hi; (void)sigma; (void)dead_zone; (void)dt;
    for (j = 0; j < 3; j++) {
        sc_real acc = R(0.0);
        sc_afz_zeta(j, u, k_e, k_d, TE, TD, er, dr, mu_e.d, mu_d.d, w.d);
        for (r = 0; r < Rn; r++)
            acc += x[j * Rn + r] * w.d[r];
        y[j] = acc;
    }
}

SC_FN int sc_adaptive_fuzzy_update(double t, const sc_real *x, const sc_real *u, sc_real *xn, sc_arr TE, sc_arr TD,
                                   sc_arr er, sc_arr dr, sc_arr k_e, sc_arr k_d, sc_arr gamma, sc_arr theta0,
                                   sc_arr lo, sc_arr hi, sc_arr sigma, sc_arr dead_zone, sc_real dt, sc_buf mu_e,
                                   sc_buf mu_d, sc_buf w)
{
    int64_t Rn = w.n0, r;
    int j;
    (void)t;
    for (j = 0; j < 3; j++) {
        sc_real S = u[6 + j], drive;
        sc_afz_zeta(j, u, k_e, k_d, TE, TD, er, dr, mu_e.d, mu_d.d, w.d);
        drive = SC_FABS(S) > dead_zone.d[j] ? gamma.d[j] * S : R(0.0);
        for (r = 0; r < Rn; r++) {
            sc_real th = x[j * Rn + r];
            sc_real rate = drive * w.d[r] - sigma.d[j] * (th - theta0.d[j * theta0.n1 + r]);
            xn[j * Rn + r] = sc_min(sc_max(th + dt * rate, lo.d[j]), hi.d[j]);
        }
    }
    return 0;
}
