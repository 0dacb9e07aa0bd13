/* Fuzzy equivalent block in C, as the numba twins of spherectl.controllers._twin_fuzzy:
 * tau_eq_j = k_u_j fis(clip(k_e_j e_j), clip(k_d_j edot_j)) with the FIS as its exact Mamdani tables
 * (needs spherectl/fuzzy/_mamdani.c) or as its bilinear lookup table (LookupFIS._interp). */

SC_FN void sc_fuzzy_mamdani_output(double t, const sc_real *x, const sc_real *u, sc_real *y, sc_arr k_e, sc_arr k_d,
                                   sc_arr k_u, sc_arr lo, sc_arr hi, sc_arr IN, sc_arr OUT, sc_arr RUL, sc_arr ST,
                                   sc_arr P, sc_buf X, sc_buf mu, sc_buf levs, sc_buf lev, sc_ibuf sett,
                                   sc_buf cand, sc_buf b0, sc_buf b1, sc_buf b2, sc_buf b3, sc_buf b4)
{
    int j;
    (void)t; (void)x;
    for (j = 0; j < 3; j++) {
        sc_real v0 = k_e.d[j] * u[j], v1 = k_d.d[j] * u[3 + j];
        X.d[0] = sc_min(sc_max(v0, lo.d[0]), hi.d[0]);
        X.d[1] = sc_min(sc_max(v1, lo.d[1]), hi.d[1]);
        y[j] = k_u.d[j] * sc_mam_point(X.d, IN, OUT, RUL, ST, P, mu.d, levs.d, lev.d, sett.d, cand.d, b0.d, b1.d,
                                       b2.d, b3.d, b4.d);
    }
}

SC_FN void sc_lookup_locate(sc_real x, sc_arr a, int uniform, int64_t *k_out, sc_real *f_out)
{
    int64_t n = a.n0, k;
    if (uniform) {
        sc_real v = (x - a.d[0]) * ((sc_real)(n - 1) / (a.d[n - 1] - a.d[0]));
        k = (int64_t)v;
        if (n - 2 < k)
            k = n - 2;
        if (0 > k)
            k = 0;
        *k_out = k;
        *f_out = v - (sc_real)k;
        return;
    }
    k = 0;
    while (k < n && a.d[k] <= x)  /* searchsorted(a, x, side="right") */
        k++;
    k -= 1;
    if (n - 2 < k)
        k = n - 2;
    if (0 > k)
        k = 0;
    *k_out = k;
    *f_out = (x - a.d[k]) / (a.d[k + 1] - a.d[k]);
}

/* Bilinear interpolation of a 2-input LookupFIS (LookupFIS._interp). */
SC_FN sc_real sc_lookup2(sc_real x0, sc_real x1, sc_arr a0, sc_arr a1, sc_arr flat, sc_barr uni)
{
    int64_t k0, k1, s0 = a1.n0, base;
    sc_real f0, f1, lo_, hi_;
    sc_lookup_locate(x0, a0, uni.d[0], &k0, &f0);
    sc_lookup_locate(x1, a1, uni.d[1], &k1, &f1);
    base = k0 * s0 + k1;
    lo_ = flat.d[base] + f1 * (flat.d[base + 1] - flat.d[base]);
    hi_ = flat.d[base + s0] + f1 * (flat.d[base + s0 + 1] - flat.d[base + s0]);
    return lo_ + f0 * (hi_ - lo_);
}

SC_FN void sc_fuzzy_lookup_output(double t, const sc_real *x, const sc_real *u, sc_real *y, sc_arr k_e, sc_arr k_d,
                                  sc_arr k_u, sc_arr lo, sc_arr hi, sc_arr a0, sc_arr a1, sc_arr flat, sc_barr uni)
{
    int j;
    (void)t; (void)x;
    for (j = 0; j < 3; j++) {
        sc_real v0 = sc_min(sc_max(k_e.d[j] * u[j], lo.d[0]), hi.d[0]);
        sc_real v1 = sc_min(sc_max(k_d.d[j] * u[3 + j], lo.d[1]), hi.d[1]);
        y[j] = k_u.d[j] * sc_lookup2(v0, v1, a0, a1, flat, uni);
    }
}
