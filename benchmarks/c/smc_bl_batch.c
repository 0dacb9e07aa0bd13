/* Hand-written C loop of the smc-bl closed loop, batch form: the baseline of benchmarks/bench_studies.py.
 * The step is the hand loop of benchmarks/c/smc_bl_hand.c (issue 23; the same maths, copied so this file
 * builds alone): circle reference, tracking error, surface S = edot + lam e, model equivalent
 * H(q) a + N(q, qdot) with a = qd_ddot + lam edot, boundary-layer switching K sat(S / phi), rotor RK4
 * (zero-order hold). hand_batch runs N rows (own parameters each: the inertia perturbation) one after
 * another on one core, without recording: the per-core cost of the loop maths. */
#include <math.h>
#include <stdint.h>

typedef struct { double Ia, Ip, f[3], mgl, lam[3], K[3], phi[3], r, w, spin, ph; int nsub; } hand_par;

static void nbias(double q0, double sb, double cb, const double *v, const hand_par *p, double *b)
{
    double sbcb = sb * cb;
    b[0] = 2.0 * (p->Ip - p->Ia) * sbcb * v[0] * v[1] + p->Ip * cb * v[1] * v[2];
    b[1] = (p->Ia - p->Ip) * sbcb * v[0] * v[0] - p->Ip * cb * v[0] * v[2];
    b[2] = p->Ip * cb * v[0] * v[1];
    if (p->mgl != 0.0) { b[0] -= p->mgl * sin(q0) * cb; b[1] -= p->mgl * cos(q0) * sb; }
    if (p->f[0] != 0.0 || p->f[1] != 0.0 || p->f[2] != 0.0) { b[0] += p->f[0] * v[0]; b[1] += p->f[1] * v[1]; b[2] += p->f[2] * v[2]; }
}

static void accel(const double *z, const double *tq, const hand_par *p, double *a)
{
    double sb = sin(z[1]), cb = cos(z[1]), b[3], add;
    nbias(z[0], sb, cb, z + 3, p, b);
    add = ((tq[0] - b[0]) - sb * (tq[2] - b[2])) / (p->Ia * cb * cb);
    a[0] = add; a[1] = (tq[1] - b[1]) / p->Ia; a[2] = (tq[2] - b[2]) / p->Ip - sb * add;
}

static void rk4(double *y, const double *tq, const hand_par *p, double h)
{
    double k1[6], k2[6], k3[6], k4[6], z[6];
    int s, i;
    for (s = 0; s < p->nsub; s++) {
        for (i = 0; i < 3; i++) k1[i] = y[3 + i];
        accel(y, tq, p, k1 + 3);
        for (i = 0; i < 6; i++) z[i] = y[i] + 0.5 * h * k1[i];
        for (i = 0; i < 3; i++) k2[i] = z[3 + i];
        accel(z, tq, p, k2 + 3);
        for (i = 0; i < 6; i++) z[i] = y[i] + 0.5 * h * k2[i];
        for (i = 0; i < 3; i++) k3[i] = z[3 + i];
        accel(z, tq, p, k3 + 3);
        for (i = 0; i < 6; i++) z[i] = y[i] + h * k3[i];
        for (i = 0; i < 3; i++) k4[i] = z[3 + i];
        accel(z, tq, p, k4 + 3);
        for (i = 0; i < 6; i++) y[i] = y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

/* n steps of dt from x (6 states, updated); q_out[k*3 + i] = q_i at step k */
static void hand_run(const hand_par *p, double dt, int64_t n, double *x, double *q_out)
{
    double sr = sin(p->r), cr = cos(p->r);
    int64_t k;
    int i;
    for (k = 0; k < n; k++) {
        double t = (double)k * dt, th = p->w * t + p->ph, sth = sin(th), cth = cos(th);
        double E = 1.0 - (sr * cth) * (sr * cth), rE = sqrt(E), qd[3], qdd[3], qddd[3], e[3], ed[3], S[3], a[3];
        double sb = sin(x[1]), cb = cos(x[1]), b[3], tq[3], H00, H02;
        qd[0] = atan2(-sr * sth, cr); qd[1] = asin(sr * cth); qd[2] = p->spin * t;
        qdd[0] = -p->w * sr * cr * cth / E; qdd[1] = -p->w * sr * sth / rE; qdd[2] = p->spin;
        qddd[0] = p->w * p->w * sr * cr * sth * (1.0 + (sr * cth) * (sr * cth)) / (E * E);
        qddd[1] = -(p->w * p->w) * sr * cr * cr * cth / (E * rE); qddd[2] = 0.0;
        for (i = 0; i < 3; i++) {
            double v;
            e[i] = qd[i] - x[i]; ed[i] = qdd[i] - x[3 + i]; S[i] = ed[i] + p->lam[i] * e[i];
            a[i] = qddd[i] + p->lam[i] * ed[i];
            v = S[i] / p->phi[i];
            tq[i] = p->K[i] * (v < -1.0 ? -1.0 : (v > 1.0 ? 1.0 : v));
        }
        H00 = p->Ia * cb * cb + p->Ip * sb * sb; H02 = p->Ip * sb;
        nbias(x[0], sb, cb, x + 3, p, b);
        tq[0] += H00 * a[0] + H02 * a[2] + b[0];
        tq[1] += p->Ia * a[1] + b[1];
        tq[2] += H02 * a[0] + p->Ip * a[2] + b[2];
        if (q_out) for (i = 0; i < 3; i++) q_out[3 * k + i] = x[i];
        rk4(x, tq, p, dt / p->nsub);
    }
}

/* N rows of n steps: parameters p[r], state x[6 r .. 6 r + 5] (updated); nothing recorded (buf unused) */
void hand_batch(const hand_par *p, double dt, int64_t n, int64_t N, double *x, double *buf)
{
    int64_t r;
    (void)buf;
    for (r = 0; r < N; r++) hand_run(p + r, dt, n, x + 6 * r, 0);
}

void hand_single(const hand_par *p, double dt, int64_t n, double *x, double *q_out) { hand_run(p, dt, n, x, q_out); }
