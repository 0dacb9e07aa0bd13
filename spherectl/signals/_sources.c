/* Time-only sources in C, as the numba twins of spherectl.signals._twin: references
 * (circle, step, ramp, sine), the counter-based noise (splitmix64 words, Box-Muller) and the step, sine
 * and summed disturbances. The generator's constants (SC_NOISE_*) and SC_SAMPLE_EPS are written by
 * spherectl.codegen from spherectl.signals.noise / disturbance (one source of truth). */

SC_FN void sc_circle_output(double t, const sc_real *x, const sc_real *u, sc_real *y, sc_real r, sc_real w,
                            sc_real spin, sc_real ph, sc_buf sc)
{
    sc_real th, s, c, sth, cth, E, rE;
    (void)x; (void)u;
    if (sc.d[0] == R(0.0)) {
        sc.d[1] = SC_SIN(r);
        sc.d[2] = SC_COS(r);
        sc.d[0] = R(1.0);
    }
    th = w * (sc_real)t + ph;
    s = sc.d[1];
    c = sc.d[2];
    sth = SC_SIN(th);
    cth = SC_COS(th);
    E = R(1.0) - (s * cth) * (s * cth);
    rE = SC_SQRT(E);
    y[0] = SC_ATAN2(-s * sth, c);
    y[1] = SC_ASIN(s * cth);
    y[2] = spin * (sc_real)t;
    y[3] = -w * s * c * cth / E;
    y[4] = -w * s * sth / rE;
    y[5] = spin + R(0.0);
    y[6] = (w * w) * s * c * sth * (R(1.0) + (s * cth) * (s * cth)) / (E * E);
    y[7] = -(w * w) * s * (c * c) * cth / (E * rE);
    y[8] = R(0.0) * w;
}

/* (s, h, dh, ddh) of references._smoothstep */
SC_FN void sc_smoothstep(double t, sc_real t0, sc_real width, sc_real *o)
{
    sc_real w, s;
    if (width <= R(0.0)) {
        w = R(1.0);
        s = (sc_real)t >= t0 ? R(1.0) : R(0.0);
    } else {
        w = width;
        s = sc_min(sc_max(((sc_real)t - t0) / w, R(0.0)), R(1.0));
    }
    o[0] = s;
    o[1] = SC_POW(s, R(3.0)) * (R(10.0) - R(15.0) * s + R(6.0) * (s * s));
    o[2] = R(30.0) * (s * s) * ((R(1.0) - s) * (R(1.0) - s)) / w;
    o[3] = R(60.0) * s * (R(1.0) - s) * (R(1.0) - R(2.0) * s) / (w * w);
}

SC_FN void sc_step_output(double t, const sc_real *x, const sc_real *u, sc_real *y, sc_arr amp, sc_arr t0,
                          sc_arr rise, sc_arr init)
{
    int i;
    sc_real o[4];
    (void)x; (void)u;
    for (i = 0; i < 3; i++) {
        sc_smoothstep(t, t0.d[i], rise.d[i], o);
        y[i] = init.d[i] + amp.d[i] * o[1];
        y[3 + i] = amp.d[i] * o[2];
        y[6 + i] = amp.d[i] * o[3];
    }
}

SC_FN void sc_ramp_output(double t, const sc_real *x, const sc_real *u, sc_real *y, sc_arr rate, sc_arr t0,
                          sc_arr smooth, sc_arr init)
{
    int i;
    sc_real o[4];
    (void)x; (void)u;
    for (i = 0; i < 3; i++) {
        sc_real Ts, s, H, dist;
        sc_smoothstep(t, t0.d[i], smooth.d[i], o);
        s = o[0];
        Ts = smooth.d[i] > R(0.0) ? smooth.d[i] : R(0.0);
        H = SC_POW(s, R(4.0)) * (R(2.5) - R(3.0) * s + s * s);
        dist = Ts * H + sc_max((sc_real)t - t0.d[i] - Ts, R(0.0));
        y[i] = init.d[i] + rate.d[i] * dist;
        y[3 + i] = rate.d[i] * o[1];
        y[6 + i] = rate.d[i] * o[2];
    }
}

SC_FN void sc_sine_output(double t, const sc_real *x, const sc_real *u, sc_real *y, sc_arr amp, sc_arr freq,
                          sc_arr phase, sc_arr offset)
{
    int i;
    (void)x; (void)u;
    for (i = 0; i < 3; i++) {
        sc_real w = R(2.0) * SC_PI * freq.d[i], th = w * (sc_real)t + phase.d[i], sn = SC_SIN(th), cs = SC_COS(th);
        y[i] = offset.d[i] + amp.d[i] * sn;
        y[3 + i] = amp.d[i] * w * cs;
        y[6 + i] = -amp.d[i] * (w * w) * sn;
    }
}

/* Any reference from its packed fields (kind 0 circle, 1 step, 2 ramp, 3 sine), as reference_output. */
SC_FN void sc_reference_output(double t, const sc_real *x, const sc_real *u, sc_real *y, int64_t kind, sc_arr F,
                               sc_buf sc)
{
    sc_arr a = {F.d, 3, 1}, b = {F.d + 3, 3, 1}, c = {F.d + 6, 3, 1}, d = {F.d + 9, 3, 1};
    if (kind == 0)
        sc_circle_output(t, x, u, y, F.d[0], F.d[1], F.d[2], F.d[3], sc);
    else if (kind == 1)
        sc_step_output(t, x, u, y, a, b, c, d);
    else if (kind == 2)
        sc_ramp_output(t, x, u, y, a, b, c, d);
    else
        sc_sine_output(t, x, u, y, a, b, c, d);
}

/* ---- counter-based noise (spherectl.signals.noise) */

SC_FN uint64_t sc_splitmix(uint64_t z)
{
    z = (z ^ (z >> 30)) * SC_NOISE_M1;
    z = (z ^ (z >> 27)) * SC_NOISE_M2;
    return z ^ (z >> 31);
}

SC_FN double sc_uniform(uint64_t ctr, int j)
{
    uint64_t w = sc_splitmix(ctr + (uint64_t)j * SC_NOISE_H);
    return ((double)(w >> 11) + 0.5) * SC_NOISE_TWO_M53;
}

/* Channels 0..2 of standard_normal at (seed, k) into z. */
SC_FN void sc_normal3(uint64_t seed, int64_t k, sc_real *z)
{
    uint64_t ctr = sc_splitmix(sc_splitmix(seed + SC_NOISE_G) + (uint64_t)k * SC_NOISE_G);
    int p;
    for (p = 0; p < 2; p++) {
        double u0 = sc_uniform(ctr, 2 * p + 1), u1 = sc_uniform(ctr, 2 * p + 2);
        double r = sqrt(-2.0 * log(u0)), phi = 2.0 * 3.141592653589793 * u1;
        z[2 * p] = (sc_real)(r * cos(phi));
        if (p == 0)
            z[1] = (sc_real)(r * sin(phi));
    }
}

SC_FN void sc_noise_output(double t, const sc_real *x, const sc_real *u, sc_real *y, sc_arr power, uint64_t seed,
                           sc_real Ts, sc_buf z)
{
    int64_t k = (int64_t)floor(t / (double)Ts + SC_SAMPLE_EPS);
    sc_real key = (sc_real)k + R(0.5);
    int i;
    (void)x; (void)u;
    if (z.d[3] != key || (k < 0 ? -k : k) > ((int64_t)1 << 50)) {
        sc_normal3(seed, k, z.d);
        z.d[3] = key;
    }
    for (i = 0; i < 3; i++)
        y[i] = z.d[i] * SC_SQRT(power.d[i] / Ts) + R(0.0);
}

SC_FN void sc_step_disturbance_output(double t, const sc_real *x, const sc_real *u, sc_real *y, sc_arr amp,
                                      sc_arr t0)
{
    int i;
    (void)x; (void)u;
    for (i = 0; i < 3; i++)
        y[i] = ((sc_real)t >= t0.d[i] ? amp.d[i] : R(0.0)) + R(0.0) * amp.d[i];
}

SC_FN void sc_sine_disturbance_output(double t, const sc_real *x, const sc_real *u, sc_real *y, sc_arr amp,
                                      sc_arr freq, sc_arr phase, sc_arr offset)
{
    int i;
    (void)x; (void)u;
    for (i = 0; i < 3; i++) {
        sc_real th = R(2.0) * SC_PI * freq.d[i] * (sc_real)t + phase.d[i];
        y[i] = offset.d[i] + amp.d[i] * SC_SIN(th);
    }
}

/* d = d_0 + d_1 + ... over the parts (kinds: 0 noise, 1 step, 2 sine), summed in order. */
SC_FN void sc_disturbance_sum_output(double t, const sc_real *x, const sc_real *u, sc_real *y, sc_iarr kinds,
                                     sc_arr F, sc_uarr S, sc_arr Ts, sc_buf z, sc_buf tmp)
{
    int64_t p;
    int i;
    for (p = 0; p < kinds.n0; p++) {
        const sc_real *f = F.d + p * F.n1;
        sc_arr f0 = {f, 3, 1}, f1 = {f + 3, 3, 1}, f2 = {f + 6, 3, 1}, f3 = {f + 9, 3, 1};
        if (kinds.d[p] == 0) {
            sc_buf zp = {z.d + p * z.n1, z.n1, 1};
            sc_noise_output(t, x, u, tmp.d, f0, S.d[p], Ts.d[p], zp);
        } else if (kinds.d[p] == 1) {
            sc_step_disturbance_output(t, x, u, tmp.d, f0, f1);
        } else {
            sc_sine_disturbance_output(t, x, u, tmp.d, f0, f1, f2, f3);
        }
        for (i = 0; i < 3; i++)
            y[i] = p == 0 ? tmp.d[i] : y[i] + tmp.d[i];
    }
}
