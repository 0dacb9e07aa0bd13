/* Exact piecewise-linear Mamdani inference of one point in C: the one C copy of spherectl.fuzzy._numba
 * (_pwl, _eval_sets, _point, _isort, _defuzz), on the same packed tables (IN, OUT, RUL, ST, P) and the
 * same per-call work buffers. See the spherectl.fuzzy._kernel module docstring for the algorithm. */

SC_FN sc_real sc_mam_pwl(sc_real x, sc_arr IN, int64_t t, int64_t off_xs, int64_t off_ys, int64_t off_sa,
                         int64_t off_sb, int64_t nk, int64_t off_flag)
{
    const sc_real *row = IN.d + t * IN.n1;
    int64_t j = 0, i;
    sc_real v;
    while (j < nk && x >= row[off_xs + j])
        j++;
    v = row[off_sa + j] + row[off_sb + j] * x;
    if (row[off_flag] == R(0.0))
        return v;
    for (i = 0; i < nk; i++)
        if (row[off_xs + i] == x)
            if ((i > 0 && row[off_xs + i - 1] == x) || (i + 1 < nk && row[off_xs + i + 1] == x))
                if (row[off_ys + i] > v)
                    v = row[off_ys + i];
    return v;
}

/* ptr[q]: knot index of active set q found at the previous (smaller or equal) ym of this sweep; the
 * search resumes there (same index as a search from 0: knots ascend, ym does not decrease). */
SC_FN void sc_mam_eval_sets(sc_real ym, const sc_real *lev, const int64_t *sett, int64_t na, sc_arr OUT,
                            int64_t Kout, int64_t imp, int64_t agg, sc_real *ptr, sc_real *best_v_out,
                            sc_real *best_s_out)
{
    int64_t o_xs = 1, o_sa = 1 + Kout, o_sb = 1 + Kout + Kout + 1, q;
    sc_real best_v = R(0.0), best_s = R(0.0);
    int first = 1;
    for (q = 0; q < na; q++) {
        const sc_real *row = OUT.d + sett[q] * OUT.n1;
        int64_t nk = (int64_t)row[0], j = (int64_t)ptr[q];
        sc_real b, mu, c = lev[q], v, s;
        while (j < nk && ym >= row[o_xs + j])
            j++;
        ptr[q] = (sc_real)j;
        b = row[o_sb + j];
        mu = row[o_sa + j] + b * ym;
        if (imp == 0) {
            if (mu >= c) { v = c; s = R(0.0); } else { v = mu; s = b; }
        } else {
            v = c * mu;
            s = c * b;
        }
        if (agg == 0) {
            if (first || v > best_v) { best_v = v; best_s = s; first = 0; }
        } else {
            best_v += v;
            best_s += s;
        }
    }
    *best_v_out = best_v;
    *best_s_out = best_s;
}

SC_FN void sc_mam_isort(sc_real *a, int64_t n)
{
    int64_t i, j;
    for (i = 1; i < n; i++) {
        sc_real v = a[i];
        j = i - 1;
        while (j >= 0 && a[j] > v) {
            a[j + 1] = a[j];
            j--;
        }
        a[j + 1] = v;
    }
}

SC_FN sc_real sc_mam_defuzz(const sc_real *t0, const sc_real *h, const sc_real *ym, const sc_real *m,
                            const sc_real *sl, int64_t n, int64_t method, sc_real def)
{
    int64_t i;
    sc_real area = R(0.0);
    if (method == 0) {
        sc_real mom = R(0.0);
        for (i = 0; i < n; i++) {
            sc_real mh = m[i] * h[i];
            area += mh;
            mom += mh * ym[i] + sl[i] * (h[i] * h[i] * h[i]) * (R(1.0) / R(12.0));
        }
        return area > R(0.0) ? mom / area : def;
    }
    for (i = 0; i < n; i++)
        if (h[i] > R(0.0))
            area += m[i] * h[i];
    if (!(area > R(0.0)))
        return def;
    if (method == 1) {
        sc_real target = R(0.5) * area, F = R(0.0);
        for (i = 0; i < n; i++) {
            sc_real mh;
            if (!(h[i] > R(0.0)))
                continue;
            mh = m[i] * h[i];
            if (F + mh >= target) {
                sc_real rem = target - F, v0 = m[i] - R(0.5) * sl[i] * h[i], den, uu;
                den = v0 + SC_SQRT(sc_max(v0 * v0 + R(2.0) * sl[i] * rem, R(0.0)));
                uu = den > R(0.0) ? R(2.0) * rem / den : R(0.0);
                return t0[i] + sc_min(sc_max(uu, R(0.0)), h[i]);
            }
            F += mh;
        }
        return t0[n - 1] + h[n - 1];
    }
    {
        sc_real hmax = -(sc_real)INFINITY, thr, som = (sc_real)NAN, lom = (sc_real)NAN, L = R(0.0), Ly = R(0.0);
        sc_real best = (sc_real)INFINITY, near = (sc_real)NAN, s_iso = R(0.0), last = (sc_real)NAN;
        int64_t n_iso = 0;
        for (i = 0; i < n; i++)
            if (h[i] > R(0.0)) {
                sc_real v0 = m[i] - R(0.5) * sl[i] * h[i], v1 = m[i] + R(0.5) * sl[i] * h[i];
                hmax = sc_max(sc_max(hmax, v0), v1);
            }
        thr = hmax - R(1e-10);
        for (i = 0; i < n; i++) {
            sc_real v0, v1;
            if (!(h[i] > R(0.0)))
                continue;
            v0 = m[i] - R(0.5) * sl[i] * h[i];
            v1 = m[i] + R(0.5) * sl[i] * h[i];
            if (sc_max(v0, v1) >= thr) {
                sc_real a = v0 >= thr ? t0[i] : t0[i] + h[i];
                sc_real b = v1 >= thr ? t0[i] + h[i] : t0[i];
                sc_real p;
                if (som != som)
                    som = a;
                lom = b;
                p = sc_min(sc_max(R(0.0), a), b);
                if (SC_FABS(p) < best) {
                    best = SC_FABS(p);
                    near = p;
                }
                if (v0 >= thr && v1 >= thr) {
                    L += h[i];
                    Ly += h[i] * ym[i];
                } else if (last != last || SC_FABS(a - last) > R(1e-12) * sc_max(R(1.0), SC_FABS(a))) {
                    s_iso += a;
                    n_iso += 1;
                    last = a;
                }
            }
        }
        if (method == 3)
            return near;
        if (method == 4)
            return SC_FABS(som) >= SC_FABS(lom) ? som : lom;
        if (L > R(0.0))
            return Ly / L;
        return n_iso > 0 ? s_iso / (sc_real)n_iso : R(0.5) * (som + lom);
    }
}

/* The inferred output at the point X[n, :] (buffers as in spherectl.fuzzy._numba._point). */
SC_FN sc_real sc_mam_point(const sc_real *X, sc_arr IN, sc_arr OUT, sc_arr RUL, sc_arr ST, sc_arr P, sc_real *mu,
                           sc_real *levs, sc_real *lev, int64_t *sett, sc_real *cand, sc_real *pt0, sc_real *ph,
                           sc_real *pym, sc_real *pm, sc_real *psl)
{
    const sc_real *Pd = P.d;
    int64_t n_in = (int64_t)Pd[0], Ti = (int64_t)Pd[1], Kin = (int64_t)Pd[2], Kout = (int64_t)Pd[4];
    int64_t S = (int64_t)Pd[5], Hm = (int64_t)Pd[6], Rn = (int64_t)Pd[7], and_op = (int64_t)Pd[8];
    int64_t or_op = (int64_t)Pd[9], imp = (int64_t)Pd[10], agg = (int64_t)Pd[11], method = (int64_t)Pd[12];
    sc_real lo = Pd[13], hi = Pd[14], def = Pd[15];
    int64_t nst = (int64_t)Pd[16], nsets = (int64_t)Pd[17];
    int64_t t, s, r, i, na, o_ns, o_seg, o_nh, o_h, o_sup, nc, npass, npc, ps;
    sc_real smin, smax;
    for (t = 0; t < Ti; t++) {
        const sc_real *row = IN.d + t * IN.n1;
        mu[t] = sc_mam_pwl(X[(int64_t)row[1]], IN, t, 2, 2 + Kin, 2 + 2 * Kin, 3 + 3 * Kin, (int64_t)row[0],
                           4 + 4 * Kin);
    }
    for (s = 0; s < nsets; s++)
        levs[s] = R(0.0);
    for (r = 0; r < Rn; r++) {
        const sc_real *rw = RUL.d + r * RUL.n1;
        sc_real conn = rw[n_in], f = conn == R(0.0) ? R(1.0) : R(0.0);
        for (i = 0; i < n_in; i++) {
            int64_t a = (int64_t)rw[i];
            sc_real m;
            if (a == 0)
                continue;
            m = a > 0 ? mu[a - 1] : R(1.0) - mu[-a - 1];
            if (conn == R(0.0)) {
                if (and_op == 0)
                    f = m < f ? m : f;
                else
                    f = f * m;
                if (f == R(0.0))
                    break;
            } else {
                if (or_op == 0)
                    f = m > f ? m : f;
                else
                    f = f + m - f * m;
            }
        }
        f = f * rw[n_in + 2];
        if (agg == 0) {
            int64_t k = (int64_t)rw[n_in + 1];
            if (f > levs[k])
                levs[k] = f;
        } else {
            levs[r] = f;
        }
    }
    na = 0;
    for (s = 0; s < nsets; s++)
        if (levs[s] > R(0.0)) {
            lev[na] = levs[s];
            sett[na] = agg == 0 ? s : (int64_t)RUL.d[s * RUL.n1 + n_in + 1];
            na++;
        }
    if (na == 0)
        return def;
    o_ns = 1 + Kout + 2 * (Kout + 1);
    o_seg = o_ns + 1;
    o_nh = o_seg + 4 * S;
    o_h = o_nh + 1;
    o_sup = o_h + Hm;
    smin = hi;
    smax = lo;
    for (s = 0; s < na; s++) {
        const sc_real *row = OUT.d + sett[s] * OUT.n1;
        smin = sc_min(smin, row[o_sup]);
        smax = sc_max(smax, row[o_sup + 1]);
    }
    smin = sc_min(sc_max(smin, lo), hi);
    smax = sc_max(sc_min(smax, hi), smin);
    cand[0] = smin;
    cand[1] = smax;
    nc = 2;
    for (i = 0; i < nst; i++)
        if (ST.d[i] > smin && ST.d[i] < smax)
            cand[nc++] = ST.d[i];
    for (s = 0; s < na; s++) {
        const sc_real *rs = OUT.d + sett[s] * OUT.n1;
        sc_real g = imp == 0 ? R(1.0) : lev[s];
        int64_t q;
        for (q = 0; q < (int64_t)rs[o_ns]; q++) {
            sc_real x0 = rs[o_seg + 4 * q], x1 = rs[o_seg + 4 * q + 1];
            sc_real a = rs[o_seg + 4 * q + 2] * g, b = rs[o_seg + 4 * q + 3] * g;
            for (r = 0; r < na; r++) {
                const sc_real *rr = OUT.d + sett[r] * OUT.n1;
                int64_t nh, li;
                if (agg != 0 && r != s)
                    continue;
                nh = (int64_t)rr[o_nh];
                for (li = 0; li < nh + 1; li++) {
                    sc_real Lv, xc;
                    if (imp == 0) {
                        if (li == 0) {
                            Lv = lev[r];
                        } else {
                            Lv = rr[o_h + li - 1];
                            if (!(Lv < lev[r]))
                                continue;
                        }
                    } else {
                        if (li == 0)
                            continue;
                        Lv = lev[r] * rr[o_h + li - 1];
                    }
                    if (imp == 0 && Lv > lev[s])
                        continue;
                    xc = (Lv - a) / b;
                    if (xc >= x0 && xc <= x1)
                        cand[nc++] = sc_min(sc_max(xc, smin), smax);
                }
            }
            if (imp == 1 && agg == 0) {
                for (r = s + 1; r < na; r++) {
                    const sc_real *rr = OUT.d + sett[r] * OUT.n1;
                    sc_real gr = lev[r];
                    int64_t q2;
                    for (q2 = 0; q2 < (int64_t)rr[o_ns]; q2++) {
                        sc_real y0 = rr[o_seg + 4 * q2], y1 = rr[o_seg + 4 * q2 + 1];
                        sc_real c2 = rr[o_seg + 4 * q2 + 2] * gr, d2 = rr[o_seg + 4 * q2 + 3] * gr;
                        if (b != d2) {
                            sc_real xc = (c2 - a) / (b - d2);
                            if (xc >= x0 && xc <= x1 && xc >= y0 && xc <= y1)
                                cand[nc++] = sc_min(sc_max(xc, smin), smax);
                        }
                    }
                }
            }
        }
    }
    npass = agg == 2 ? 2 : 1;
    npc = 0;
    for (ps = 0; ps < npass; ps++) {
        int64_t agg_eval = agg == 0 ? 0 : 1;
        sc_real *ptr = levs;  /* free once lev/sett are known: the sweep's knot pointers */
        sc_mam_isort(cand, nc);
        npc = nc - 1;
        for (i = 0; i < na; i++)
            ptr[i] = R(0.0);
        for (i = 0; i < npc; i++) {
            sc_real t0 = cand[i], h = cand[i + 1] - t0, ym = t0 + R(0.5) * h, v, sl;
            sc_mam_eval_sets(ym, lev, sett, na, OUT, Kout, imp, agg_eval, ptr, &v, &sl);
            pt0[i] = t0;
            ph[i] = h;
            pym[i] = ym;
            pm[i] = v;
            psl[i] = sl;
        }
        if (agg == 2 && ps == 0) {
            int64_t nc0 = nc;
            for (i = 0; i < npc; i++)
                if (psl[i] != R(0.0)) {
                    sc_real yc = pym[i] + (R(1.0) - pm[i]) / psl[i];
                    if (yc > pt0[i] && yc < pt0[i] + ph[i])
                        cand[nc++] = yc;
                }
            if (nc == nc0)
                break;
        }
    }
    if (agg == 2)
        for (i = 0; i < npc; i++)
            if (pm[i] >= R(1.0)) {
                pm[i] = R(1.0);
                psl[i] = R(0.0);
            }
    return sc_mam_defuzz(pt0, ph, pym, pm, psl, npc, method, def);
}
