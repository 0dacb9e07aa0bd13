"""Optional numba twin of the exact PWL Mamdani kernel in ``_kernel.py``.

Same algorithm, same formulas, written as loops over one point at a time (see
the ``_kernel`` module docstring for the algorithm); used when numba is
importable and the system is exact-PWL (``backend="auto"`` or ``"numba"``).
Tested to equal the NumPy path to 1e-12.  The tables of a system are packed
into five arrays so a call has few arguments (numba dispatch cost grows with
the argument count).

Grid fast path.  A two-input system with min AND, min implication, max
aggregation, centroid and a rule base that is a grid (every rule ``IF x0 is A
AND x1 is B``, no NOT, at most one rule per ``(A, B)`` cell) -- the paper's
Table 1 -- is evaluated by :func:`grid_point`: it fuzzifies each input once,
fires only the cells whose two antecedent degrees are positive (at most 4 of 49
for triangular partitions) and integrates the centroid during the sweep without
storing the pieces.  It computes the same levels, the same candidate
breakpoints (but for repeats) and the same piece values with the same
operations in the same order as the general path, so its results are
bit-identical to it: a repeated breakpoint only makes a zero-length piece,
whose terms ``m * 0`` and ``s * 0`` add exactly nothing.  It takes two arrays
(``P`` and one scratch buffer) and calls nothing: in numba every array argument
of a call costs a reference-count increment and decrement (about 10 ns), which
was most of the general path's time for this system.  Its tables are appended
to ``P`` after the general layout (``P[_P_FAST]`` is 1 when it applies), so the
general path and the C kernel, which read only the first ``_P_CMAX + 1``
entries, are unchanged.
"""
from __future__ import annotations

import numpy as np

try:  # pragma: no cover - exercised when numba is installed
    import numba as _nb

    _njit = _nb.njit(cache=True, nogil=True)
    HAVE_NUMBA = True
except Exception:  # pragma: no cover
    _nb = None
    HAVE_NUMBA = False

    def _njit(f):
        return f


def available() -> bool:
    """``True`` if numba is importable."""
    return HAVE_NUMBA


# P layout (float params)
_P_NIN, _P_TI, _P_KIN, _P_T, _P_KOUT, _P_S, _P_HM, _P_R, _P_AND, _P_OR, _P_IMP, _P_AGG, _P_DEF, _P_LO, _P_HI, \
    _P_DEFAULT, _P_NST, _P_NSETS, _P_CMAX = range(19)
# grid fast path, appended (see _grid_tables): flag, terms of input 0 (T0) and 1 (T1), row width and
# offset of the copies of IN and OUT, offset of ST, of the grid, scratch entries needed, offsets of the
# two inputs' interval tables (_P_OFZ, _P_OFZ + 1)
_P_FAST, _P_T0, _P_T1, _P_WIN, _P_OIN, _P_WOUT, _P_OOUT, _P_OST, _P_OGRID, _P_WNEED, _P_OFZ = range(19, 30)
_P_HEAD = 31


@_njit
def _pwl(x, IN, t, off_xs, off_ys, off_sa, off_sb, nk, off_flag):
    # 2-D indexing throughout: array views would cost a refcount each
    j = 0
    while j < nk and x >= IN[t, off_xs + j]:
        j += 1
    v = IN[t, off_sa + j] + IN[t, off_sb + j] * x
    if IN[t, off_flag] == 0:  # flag column: no repeated knots
        return v
    for i in range(nk):
        if IN[t, off_xs + i] == x:
            if (i > 0 and IN[t, off_xs + i - 1] == x) or (i + 1 < nk and IN[t, off_xs + i + 1] == x):
                if IN[t, off_ys + i] > v:
                    v = IN[t, off_ys + i]
    return v


@_njit
def _eval_sets(ym, lev, sett, na, OUT, Kout, imp, agg, ptr):
    """Aggregated value and slope at ym over the active sets.

    ``ptr[q]``: knot index of active set ``q`` found at the previous (smaller or equal) ``ym`` of this
    sweep (0 at its start); the search resumes there, so a sweep over sorted points costs
    ``O(points + knots)`` per set instead of ``O(points x knots)``, with the same index as a search from 0
    (knots ascend; ``ym`` does not decrease within a sweep).
    """
    o_xs = 1
    o_sa = 1 + Kout
    o_sb = o_sa + Kout + 1
    best_v = 0.0
    best_s = 0.0
    first = True
    for q in range(na):
        k = sett[q]
        nk = int(OUT[k, 0])
        j = int(ptr[q])
        while j < nk and ym >= OUT[k, o_xs + j]:
            j += 1
        ptr[q] = j
        b = OUT[k, o_sb + j]
        mu = OUT[k, o_sa + j] + b * ym
        c = lev[q]
        if imp == 0:
            if mu >= c:
                v = c
                s = 0.0
            else:
                v = mu
                s = b
        else:
            v = c * mu
            s = c * b
        if agg == 0:
            if first or v > best_v:
                best_v = v
                best_s = s
                first = False
        else:
            best_v += v
            best_s += s
    return best_v, best_s


@_njit
def has_grid(P):
    """Whether the packed tables ``P`` carry the grid fast path (:func:`grid_point`)."""
    return P.shape[0] > _P_FAST and P[_P_FAST] != 0


@_njit
def _point(X, n, IN, OUT, RUL, ST, P, mu, levs, lev, sett, cand, pt0, ph, pym, pm, psl):
    if has_grid(P):
        return grid_point(X[n, 0], X[n, 1], P, cand)
    return _point_general(X, n, IN, OUT, RUL, ST, P, mu, levs, lev, sett, cand, pt0, ph, pym, pm, psl)


@_njit
def grid_point(x0, x1, P, W):
    """The general path specialised to the grid fast path (module docstring); same results, bit for bit.

    Reads only ``P`` (which carries copies of the input, output and static tables, see
    :func:`_grid_tables`) and the scratch ``W`` (``P[_P_WNEED]`` entries: degrees, their terms, levels
    per output term, levels and terms of the active sets, then the candidates and pieces). Two array arguments and no calls: every array
    argument of a numba call costs a reference-count increment and decrement, about 10 ns.
    """
    Kin = int(P[_P_KIN])
    Kout = int(P[_P_KOUT])
    lo = P[_P_LO]
    hi = P[_P_HI]
    nst = int(P[_P_NST])
    nsets = int(P[_P_NSETS])
    T0 = int(P[_P_T0])
    T1 = int(P[_P_T1])
    wi = int(P[_P_WIN])
    oi = int(P[_P_OIN])
    wo = int(P[_P_WOUT])
    oo = int(P[_P_OOUT])
    ost = int(P[_P_OST])
    og = int(P[_P_OGRID])
    Ti = T0 + T1
    w_idx = Ti
    w_levs = 2 * Ti
    w_lev = w_levs + nsets
    w_set = w_lev + nsets
    C = w_set + nsets
    # ---- fuzzify (as _pwl on the IN rows): keep the terms of positive degree, input 0 in W[0:],
    # input 1 in W[T0:] (a rule with a degree <= 0 never lifts a level under min AND); only the terms
    # listed for the interval between the input's knots that holds x (the others are 0 there)
    n0 = 0
    n1 = 0
    for inp in range(2):
        x = x0 if inp == 0 else x1
        of = int(P[_P_OFZ + inp])
        m = int(P[of])
        a = 0
        while a < m and x >= P[of + 2 + a]:
            a += 1
        base = of + 2 + m + a * (1 + int(P[of + 1]))
        for li in range(int(P[base])):
            t = int(P[base + 1 + li])
            r = oi + t * wi
            nk = int(P[r])
            j = 0
            while j < nk and x >= P[r + 2 + j]:
                j += 1
            v = P[r + 2 + 2 * Kin + j] + P[r + 3 + 3 * Kin + j] * x
            if P[r + 4 + 4 * Kin] != 0:  # flag column: repeated knots
                for i in range(nk):
                    if P[r + 2 + i] == x:
                        if (i > 0 and P[r + 1 + i] == x) or (i + 1 < nk and P[r + 3 + i] == x):
                            if P[r + 2 + Kin + i] > v:
                                v = P[r + 2 + Kin + i]
            if v > 0:
                if inp == 0:
                    W[n0] = v
                    W[w_idx + n0] = t
                    n0 += 1
                else:
                    W[T0 + n1] = v
                    W[w_idx + T0 + n1] = t - T0
                    n1 += 1
    # ---- fire the cells of two positive degrees: f = min(min(1, m0), m1) * w as the general loop does
    for k in range(nsets):
        W[w_levs + k] = 0.0
    ow = og + T0 * T1
    for a in range(n0):
        m0 = W[a]
        row = int(W[w_idx + a]) * T1
        for b in range(n1):
            c = row + int(W[w_idx + T0 + b])
            k = int(P[og + c])
            if k < 0:
                continue
            f = m0 if m0 < 1.0 else 1.0
            m1 = W[T0 + b]
            f = m1 if m1 < f else f
            f = f * P[ow + c]
            if f > W[w_levs + k]:
                W[w_levs + k] = f
    na = 0
    for k in range(nsets):  # branch-free: written always, kept when positive
        W[w_lev + na] = W[w_levs + k]
        W[w_set + na] = k
        na += 1 if W[w_levs + k] > 0 else 0
    if na == 0:
        return P[_P_DEFAULT]
    # ---- candidates: the general path's, for min implication and max aggregation
    o_ns = 1 + Kout + 2 * (Kout + 1)
    o_seg = o_ns + 1
    o_nh = o_seg + 4 * int(P[_P_S])
    o_h = o_nh + 1
    o_sup = o_h + int(P[_P_HM])
    smin = hi
    smax = lo
    for q in range(na):
        rk = oo + int(W[w_set + q]) * wo
        smin = min(smin, P[rk + o_sup])
        smax = max(smax, P[rk + o_sup + 1])
    smin = min(max(smin, lo), hi)
    smax = max(min(smax, hi), smin)
    # the static ones strictly inside (smin, smax): a run of the sorted copy of ST; so smin, that run
    # and smax come sorted and the insertion sort below only moves the others
    W[C] = smin
    nc = 1
    i = 0
    while i < nst and not P[ost + i] > smin:
        i += 1
    while i < nst and P[ost + i] < smax:
        W[C + nc] = P[ost + i]
        nc += 1
        i += 1
    W[C + nc] = smax
    nc += 1
    # the crossings of the sets' sloped segments with the levels, each in its own slot from D on (NaN: not
    # kept), so that no slot's address waits for an earlier division; D = C + 2 + nst is past the run
    D = C + 2 + nst
    nd = 0
    for q in range(na):
        rs = oo + int(W[w_set + q]) * wo
        ls = W[w_lev + q]
        for g in range(int(P[rs + o_ns])):
            xa = P[rs + o_seg + 4 * g]
            xb = P[rs + o_seg + 4 * g + 1]
            sa = P[rs + o_seg + 4 * g + 2]
            sb = P[rs + o_seg + 4 * g + 3]
            for r in range(na):
                rr = oo + int(W[w_set + r]) * wo
                lr = W[w_lev + r]
                for li in range(int(P[rr + o_nh]) + 1):
                    if li == 0:
                        L = lr
                    else:
                        L = P[rr + o_h + li - 1]
                        if not L < lr:
                            continue
                    xc = (L - sa) / sb
                    # kept if L <= ls (q's sloped part stays below its own level) and on segment g
                    keep = xc >= xa and xc <= xb and not L > ls
                    W[D + nd] = min(max(xc, smin), smax) if keep else np.nan
                    nd += 1
    for k in range(nd):  # insertion into the sorted run (as _isort); the run's end never passes slot k
        v = W[D + k]
        if v == v:
            j = nc - 1
            while j >= 0 and W[C + j] > v:
                W[C + j + 1] = W[C + j]
                j -= 1
            W[C + j + 1] = v
            nc += 1
    # ---- sweep and centroid (as _eval_sets and _defuzz), set by set: the pieces of positive length (a
    # repeated candidate's piece adds m * 0 and s * 0, exactly nothing), their midpoints over the
    # candidates (W[C:], each written after it is read), lengths at W[C + M:]; the running maximum of
    # the implied sets (value, slope) at W[C + 2 M:], W[C + 3 M:], taken as _eval_sets takes it
    M = nc
    npc = 0
    for i in range(nc - 1):
        t0 = W[C + i]
        h = W[C + i + 1] - t0
        if h == 0.0:
            continue
        W[C + npc] = t0 + 0.5 * h
        W[C + M + npc] = h
        npc += 1
    o_sa = 1 + Kout
    o_sb = o_sa + Kout + 1
    area = 0.0
    mom = 0.0
    for q in range(na):
        rk = oo + int(W[w_set + q]) * wo
        nk = int(P[rk])
        c = W[w_lev + q]
        j = 0  # the knot search of _eval_sets, resumed at the previous piece; its segment kept while ym < xn
        xn = P[rk + 1]
        ca = P[rk + o_sa]
        cb = P[rk + o_sb]
        last = q == na - 1
        for i in range(npc):
            ym = W[C + i]
            if ym >= xn:
                while j < nk and ym >= P[rk + 1 + j]:
                    j += 1
                xn = P[rk + 1 + j] if j < nk else np.inf
                ca = P[rk + o_sa + j]
                cb = P[rk + o_sb + j]
            mu = ca + cb * ym
            v = c if mu >= c else mu
            sl = 0.0 if mu >= c else cb
            if q > 0:
                take = v > W[C + 2 * M + i]
                v = v if take else W[C + 2 * M + i]
                sl = sl if take else W[C + 3 * M + i]
            if last:  # the aggregated set on this piece: integrate (as _defuzz, piece by piece in order)
                h = W[C + M + i]
                mh = v * h
                area += mh
                mom += mh * ym + sl * (h * h * h) * (1.0 / 12.0)
            else:
                W[C + 2 * M + i] = v
                W[C + 3 * M + i] = sl
    return mom / area if area > 0 else P[_P_DEFAULT]


@_njit
def _point_general(X, n, IN, OUT, RUL, ST, P, mu, levs, lev, sett, cand, pt0, ph, pym, pm, psl):
    n_in = int(P[_P_NIN])
    Ti = int(P[_P_TI])
    Kin = int(P[_P_KIN])
    Kout = int(P[_P_KOUT])
    S = int(P[_P_S])
    Hm = int(P[_P_HM])
    R = int(P[_P_R])
    and_op = int(P[_P_AND])
    or_op = int(P[_P_OR])
    imp = int(P[_P_IMP])
    agg = int(P[_P_AGG])
    method = int(P[_P_DEF])
    lo = P[_P_LO]
    hi = P[_P_HI]
    default = P[_P_DEFAULT]
    nst = int(P[_P_NST])
    nsets = int(P[_P_NSETS])
    # ---- fuzzify (IN row: nk, var, xs[K], ys[K], sa[K+1], sb[K+1])
    for t in range(Ti):
        mu[t] = _pwl(X[n, int(IN[t, 1])], IN, t, 2, 2 + Kin, 2 + 2 * Kin, 3 + 3 * Kin, int(IN[t, 0]), 4 + 4 * Kin)
    # ---- fire and levels (RUL row: ant[n_in], conn, cons, w)
    for s in range(nsets):
        levs[s] = 0.0
    for r in range(R):
        conn = RUL[r, n_in]
        f = 1.0 if conn == 0 else 0.0
        for i in range(n_in):
            a = int(RUL[r, i])
            if a == 0:
                continue
            m = mu[a - 1] if a > 0 else 1.0 - mu[-a - 1]
            if conn == 0:
                if and_op == 0:
                    f = m if m < f else f
                else:
                    f = f * m
                if f == 0.0:
                    break  # min/prod of memberships: stays 0
            else:
                if or_op == 0:
                    f = m if m > f else f
                else:
                    f = f + m - f * m
        f = f * RUL[r, n_in + 2]
        if agg == 0:
            k = int(RUL[r, n_in + 1])
            if f > levs[k]:
                levs[k] = f
        else:
            levs[r] = f
    na = 0
    for s in range(nsets):
        if levs[s] > 0:
            lev[na] = levs[s]
            sett[na] = s if agg == 0 else int(RUL[s, n_in + 1])
            na += 1
    if na == 0:
        return default
    # ---- candidates (OUT row: nk, xs[K], sa[K+1], sb[K+1], ns, seg[S*4], nh, h[Hm])
    o_ns = 1 + Kout + 2 * (Kout + 1)
    o_seg = o_ns + 1
    o_nh = o_seg + 4 * S
    o_h = o_nh + 1
    # static candidates only inside the hull of the active sets' supports
    # (equivalent to clipping them onto the hull: zero-length pieces)
    o_sup = o_h + Hm
    smin = hi
    smax = lo
    for s in range(na):
        k = sett[s]
        smin = min(smin, OUT[k, o_sup])
        smax = max(smax, OUT[k, o_sup + 1])
    smin = min(max(smin, lo), hi)
    smax = max(min(smax, hi), smin)
    nc = 0
    cand[nc] = smin
    cand[nc + 1] = smax
    nc = 2
    for i in range(nst):
        if ST[i] > smin and ST[i] < smax:
            cand[nc] = ST[i]
            nc += 1
    for s in range(na):
        ks = sett[s]
        g = 1.0 if imp == 0 else lev[s]
        for q in range(int(OUT[ks, o_ns])):
            x0 = OUT[ks, o_seg + 4 * q]
            x1 = OUT[ks, o_seg + 4 * q + 1]
            a = OUT[ks, o_seg + 4 * q + 2] * g
            b = OUT[ks, o_seg + 4 * q + 3] * g
            for r in range(na):
                if agg != 0 and r != s:
                    continue
                kr = sett[r]
                nh = int(OUT[kr, o_nh])
                for li in range(nh + 1):
                    if imp == 0:
                        if li == 0:
                            L = lev[r]
                        else:
                            L = OUT[kr, o_h + li - 1]
                            if not L < lev[r]:
                                continue
                    else:
                        if li == 0:
                            continue
                        L = lev[r] * OUT[kr, o_h + li - 1]
                    if imp == 0 and L > lev[s]:
                        continue  # s's sloped part stays below its own level
                    xc = (L - a) / b
                    if xc >= x0 and xc <= x1:
                        cand[nc] = min(max(xc, smin), smax)
                        nc += 1
            if imp == 1 and agg == 0:
                for r in range(s + 1, na):
                    kr = sett[r]
                    gr = lev[r]
                    for q2 in range(int(OUT[kr, o_ns])):
                        y0 = OUT[kr, o_seg + 4 * q2]
                        y1 = OUT[kr, o_seg + 4 * q2 + 1]
                        c2 = OUT[kr, o_seg + 4 * q2 + 2] * gr
                        d2 = OUT[kr, o_seg + 4 * q2 + 3] * gr
                        if b != d2:
                            xc = (c2 - a) / (b - d2)
                            if xc >= x0 and xc <= x1 and xc >= y0 and xc <= y1:
                                cand[nc] = min(max(xc, smin), smax)
                                nc += 1
    npass = 2 if agg == 2 else 1
    npc = 0
    for ps in range(npass):
        _isort(cand, nc)
        npc = nc - 1
        agg_eval = 0 if agg == 0 else 1
        ptr = levs  # free once lev/sett are known: the sweep's knot pointers (small integers, exact as floats)
        for q in range(na):
            ptr[q] = 0.0
        for i in range(npc):
            t0 = cand[i]
            h = cand[i + 1] - t0
            ym = t0 + 0.5 * h
            v, sl = _eval_sets(ym, lev, sett, na, OUT, Kout, imp, agg_eval, ptr)
            pt0[i] = t0
            ph[i] = h
            pym[i] = ym
            pm[i] = v
            psl[i] = sl
        if agg == 2:
            if ps == 0:
                nc0 = nc
                for i in range(npc):
                    if psl[i] != 0:
                        yc = pym[i] + (1.0 - pm[i]) / psl[i]
                        if yc > pt0[i] and yc < pt0[i] + ph[i]:
                            cand[nc] = yc
                            nc += 1
                if nc == nc0:
                    break
    if agg == 2:
        for i in range(npc):
            if pm[i] >= 1.0:
                pm[i] = 1.0
                psl[i] = 0.0
    return _defuzz(pt0, ph, pym, pm, psl, npc, method, default)


@_njit
def _isort(a, n):
    # insertion sort: faster than np.sort for the ~30 candidates of a point
    for i in range(1, n):
        v = a[i]
        j = i - 1
        while j >= 0 and a[j] > v:
            a[j + 1] = a[j]
            j -= 1
        a[j + 1] = v


@_njit
def _defuzz(t0, h, ym, m, sl, n, method, default):
    if method == 0:
        area = 0.0
        mom = 0.0
        for i in range(n):
            mh = m[i] * h[i]
            area += mh
            mom += mh * ym[i] + sl[i] * (h[i] * h[i] * h[i]) * (1.0 / 12.0)
        return mom / area if area > 0 else default
    area = 0.0
    for i in range(n):
        if h[i] > 0:
            area += m[i] * h[i]
    if not area > 0:
        return default
    if method == 1:
        target = 0.5 * area
        F = 0.0
        for i in range(n):
            if not h[i] > 0:
                continue
            mh = m[i] * h[i]
            if F + mh >= target:
                rem = target - F
                v0 = m[i] - 0.5 * sl[i] * h[i]
                den = v0 + np.sqrt(max(v0 * v0 + 2.0 * sl[i] * rem, 0.0))
                u = 2.0 * rem / den if den > 0 else 0.0
                return t0[i] + min(max(u, 0.0), h[i])
            F += mh
        return t0[n - 1] + h[n - 1]
    hmax = -np.inf
    for i in range(n):
        if h[i] > 0:
            v0 = m[i] - 0.5 * sl[i] * h[i]
            v1 = m[i] + 0.5 * sl[i] * h[i]
            hmax = max(hmax, v0, v1)
    thr = hmax - 1e-10
    som = np.nan
    lom = np.nan
    L = 0.0
    Ly = 0.0
    best = np.inf  # MATLAB som: the maximiser of smallest magnitude (leftmost on a tie)
    near = np.nan
    n_iso = 0  # mom without plateau: mean of the distinct isolated maximisers
    s_iso = 0.0
    last = np.nan
    for i in range(n):
        if not h[i] > 0:
            continue
        v0 = m[i] - 0.5 * sl[i] * h[i]
        v1 = m[i] + 0.5 * sl[i] * h[i]
        if max(v0, v1) >= thr:
            a = t0[i] if v0 >= thr else t0[i] + h[i]
            b = t0[i] + h[i] if v1 >= thr else t0[i]
            if som != som:
                som = a
            lom = b
            p = min(max(0.0, a), b)
            if abs(p) < best:
                best = abs(p)
                near = p
            if v0 >= thr and v1 >= thr:
                L += h[i]
                Ly += h[i] * ym[i]
            elif last != last or abs(a - last) > 1e-12 * max(1.0, abs(a)):  # shared endpoints count once
                s_iso += a
                n_iso += 1
                last = a
    if method == 3:
        return near
    if method == 4:  # MATLAB lom: the maximiser of largest magnitude (leftmost on a tie)
        return som if abs(som) >= abs(lom) else lom
    if L > 0:
        return Ly / L
    return s_iso / n_iso if n_iso > 0 else 0.5 * (som + lom)


@_njit
def _bufs(P):
    Ti = int(P[_P_TI])
    nsets = int(P[_P_NSETS])
    C = int(P[_P_CMAX])
    return (np.empty(Ti), np.empty(nsets), np.empty(nsets), np.empty(nsets, np.int64), np.empty(C),
            np.empty(C), np.empty(C), np.empty(C), np.empty(C), np.empty(C))


@_njit
def batch(X, IN, OUT, RUL, ST, P, out):
    mu, levs, lev, sett, cand, a, b, c, d, e = _bufs(P)
    if has_grid(P):
        for n in range(X.shape[0]):
            out[n] = grid_point(X[n, 0], X[n, 1], P, cand)
        return out
    for n in range(X.shape[0]):
        out[n] = _point_general(X, n, IN, OUT, RUL, ST, P, mu, levs, lev, sett, cand, a, b, c, d, e)
    return out


@_njit
def scalar2(x0, x1, IN, OUT, RUL, ST, P):
    mu, levs, lev, sett, cand, a, b, c, d, e = _bufs(P)
    if has_grid(P):
        return grid_point(x0, x1, P, cand)
    x = np.empty((1, 2))
    x[0, 0] = x0
    x[0, 1] = x1
    return _point_general(x, 0, IN, OUT, RUL, ST, P, mu, levs, lev, sett, cand, a, b, c, d, e)


@_njit
def scalarn(x, IN, OUT, RUL, ST, P):
    mu, levs, lev, sett, cand, a, b, c, d, e = _bufs(P)
    return _point(x.reshape(1, -1), 0, IN, OUT, RUL, ST, P, mu, levs, lev, sett, cand, a, b, c, d, e)


def _grid_tables(fis, IN, OUT, RUL, ST, cmax):
    """Entries ``P[_P_FAST:]`` of the grid fast path (module docstring), or None when it does not apply.

    After the header: IN and OUT row by row, ST sorted, then the grid: the consequent term of the
    rule of cell ``(i, j)`` (term ``i`` of input 0, ``j`` of input 1) at ``i * T1 + j`` (-1: no
    rule), and its weight ``T0 * T1`` entries later, then the two inputs' interval tables: ``m``,
    ``L``, the ``m`` knots, then per interval the count and ``L`` slots of its terms.
    """
    if (len(fis.inputs) != 2 or (fis._and, fis._imp, fis._agg, fis._defuzz_code) != (0, 0, 0, 0)
            or len(fis.rules) == 0):
        return None
    off = [int(o) for o in fis._tin.offsets]
    T0, T1 = off[1] - off[0], off[2] - off[1]
    T = fis._tout.XS.shape[0]
    ant = RUL[:, :2].astype(np.int64)
    if not ((RUL[:, 2] == 0).all() and (ant[:, 0] >= 1).all() and (ant[:, 0] <= T0).all()
            and (ant[:, 1] > T0).all() and (ant[:, 1] <= T0 + T1).all()):
        return None  # an OR, a NOT, a missing antecedent or a term of the other input
    if not ((RUL[:, 3] >= 0).all() and (RUL[:, 3] < T).all()):  # pragma: no cover - defensive
        return None
    cell = (ant[:, 0] - 1) * T1 + (ant[:, 1] - 1 - T0)
    if np.unique(cell).size != cell.size:
        return None  # two rules on one cell
    cons = np.full(T0 * T1, -1.0)
    w = np.zeros(T0 * T1)
    cons[cell] = RUL[:, 3]
    w[cell] = RUL[:, 4]
    # scratch of grid_point; candidates: the hull's ends, static ones, every sloped segment at every level
    ncand = 2 + len(ST) + int(fis._tout.NS.sum()) * (T + int(fis._tout.NH.sum()))
    need = 2 * (T0 + T1) + 3 * T + 4 * ncand
    if need > cmax:  # pragma: no cover - more than the general path's buffers (not for table-like systems)
        return None
    # per input: its m distinct knots B and, for each of the m + 1 intervals [B[a-1], B[a]) (B[-1] = -inf,
    # B[m] = inf), the terms that may be positive there: all but those 0 left of their first knot with it
    # >= B[a], or 0 right of their last one with it < B[a-1] (or = B[a-1] and no repeated knots)
    tin = fis._tin
    fz = []
    for i in range(2):
        terms = range(off[i], off[i + 1])
        nk = {t: int(tin.NK[t]) for t in terms}
        B = np.unique(np.concatenate([tin.XS[t, : nk[t]] for t in terms]))
        lo_b = np.concatenate([[-np.inf], B])
        hi_b = np.concatenate([B, [np.inf]])
        lists = []
        for a in range(len(B) + 1):
            keep = []
            for t in terms:
                zl = tin.SA[t, 0] == 0 and tin.SB[t, 0] == 0
                zr = tin.SA[t, nk[t]] == 0 and tin.SB[t, nk[t]] == 0
                first, last = tin.XS[t, 0], tin.XS[t, nk[t] - 1]
                flag = IN[t, 4 + 4 * tin.XS.shape[1]] != 0
                if (zl and first >= hi_b[a]) or (zr and (last < lo_b[a] or (last == lo_b[a] and not flag))):
                    continue
                keep.append(t)
            lists.append(keep)
        L = max(len(k) for k in lists)
        fz.append(np.concatenate([[len(B), L], B] + [[len(k)] + k + [0] * (L - len(k)) for k in lists]))
    o_in = _P_HEAD
    o_out = o_in + IN.size
    o_st = o_out + OUT.size
    o_grid = o_st + ST.size
    o_fz = o_grid + 2 * cons.size
    head = [1.0, T0, T1, IN.shape[1], o_in, OUT.shape[1], o_out, o_st, o_grid, need, o_fz, o_fz + fz[0].size]
    assert len(head) == _P_HEAD - _P_FAST
    return np.concatenate([head, IN.ravel(), OUT.ravel(), np.sort(ST), cons, w, fz[0], fz[1]])


class NumbaKernel:
    """Packed tables of one exact-PWL Mamdani system and its numba entry points."""

    def __init__(self, fis):
        tin, tout = fis._tin, fis._tout
        Ti, Kin = tin.XS.shape
        IN = np.zeros((Ti, 5 + 4 * Kin))
        IN[:, 0] = tin.NK
        IN[:, 1] = tin.term_var
        IN[:, 2 : 2 + Kin] = tin.XS
        IN[:, 2 + Kin : 2 + 2 * Kin] = tin.YS
        IN[:, 2 + 2 * Kin : 3 + 3 * Kin] = tin.SA
        IN[:, 3 + 3 * Kin : 4 + 4 * Kin] = tin.SB
        IN[:, 4 + 4 * Kin] = [float(np.isfinite(jx).any()) for jx in tin.JX]  # any vertical edge taking the max
        T, Kout = tout.XS.shape
        S = tout.SEG.shape[1]
        Hm = tout.H.shape[1]
        OUT = np.zeros((T, 1 + Kout + 2 * (Kout + 1) + 1 + 4 * S + 1 + Hm + 2))
        OUT[:, 0] = tout.NK
        OUT[:, 1 : 1 + Kout] = tout.XS
        o = 1 + Kout
        OUT[:, o : o + Kout + 1] = tout.SA
        o += Kout + 1
        OUT[:, o : o + Kout + 1] = tout.SB
        o += Kout + 1
        OUT[:, o] = tout.NS
        OUT[:, o + 1 : o + 1 + 4 * S] = np.nan_to_num(tout.SEG.reshape(T, -1), nan=0.0)
        o += 1 + 4 * S
        OUT[:, o] = tout.NH
        OUT[:, o + 1 : o + 1 + Hm] = np.nan_to_num(tout.H, nan=0.0)
        OUT[:, o + 1 + Hm] = tout.SUP[:, 0]
        OUT[:, o + 2 + Hm] = tout.SUP[:, 1]
        n_in = len(fis.inputs)
        R = len(fis.rules)
        RUL = np.zeros((R, n_in + 3))
        RUL[:, :n_in] = fis._ant
        RUL[:, n_in] = fis._conn
        RUL[:, n_in + 1] = fis._cons
        RUL[:, n_in + 2] = fis._w
        ST = np.ascontiguousarray(fis._static, float)
        nsets = T if fis._agg == 0 else R
        # candidate bound: static + (sets * S) * (sets * (Hm + 1)) + pairs * S^2, doubled for bounded sum
        cmax = len(ST) + nsets * S * nsets * (Hm + 1) + nsets * nsets * S * S + 4
        cmax *= 2
        P = np.zeros(19)
        P[:] = [n_in, Ti, Kin, T, Kout, S, Hm, R, fis._and, fis._or, fis._imp, fis._agg, fis._defuzz_code,
                fis._dom[0], fis._dom[1], fis.default, len(ST), nsets, cmax]
        grid = _grid_tables(fis, IN, OUT, RUL, ST, cmax)
        if grid is not None:
            P = np.concatenate([P, grid])
        self.tables = (IN, OUT, RUL, ST, P)
        self.n_in = n_in
        self.fast = grid is not None

    def batch(self, X):
        X = np.ascontiguousarray(X, float)
        return batch(X, *self.tables, np.empty(X.shape[0]))

    def scalar(self, xs):
        if self.n_in == 2:
            return scalar2(xs[0], xs[1], *self.tables)
        return scalarn(np.array(xs, float), *self.tables)
