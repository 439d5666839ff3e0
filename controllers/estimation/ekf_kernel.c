/* One EKF.update in C: every prediction and correction of one control step.
 *
 * controllers/estimation/kernel.py appends this file to the CasADi-generated C of the four
 * model functions (ekf_predict, ekf_accel, ekf_att, ekf_pos; see ekf.py's _functions) and
 * compiles both into one library. The numpy path in ekf.py is the reference: same steps, same
 * order, so the two agree to round-off (tests/integration/test_ekf_kernel.py).
 *
 * cfg:   [tau_s, compensate_latency (0/1), q_rate (nz), r (4, one variance per sensor kind)]
 * st:    [t_s, applied (4), u (4), command (4), z (nz), P (nz x nz, row-major)], updated in place
 * times, kinds: n samples in time order; values: their readings back to back (3 numbers each,
 * 4 for a tracker quaternion). w, iw: CasADi work vectors (sizes from Python).
 * Returns the number of Kalman corrections made, or -1 (nothing changed) when a group of
 * samples with one timestamp has more than MAX_ROWS rows, -2 for an unknown kind.
 */
#include <math.h>
#include <string.h>

typedef long long int qs_int;
int ekf_predict(const double **arg, double **res, qs_int *iw, double *w, int mem);
int ekf_accel(const double **arg, double **res, qs_int *iw, double *w, int mem);
int ekf_att(const double **arg, double **res, qs_int *iw, double *w, int mem);
int ekf_pos(const double **arg, double **res, qs_int *iw, double *w, int mem);

enum { GYRO = 0, ACCEL = 1, TRACKER_POS = 2, TRACKER_QUAT = 3 };
#define NZ_MAX 15
#define MAX_ROWS 24

typedef struct {
    int nz;
    double tau, compensate;
    const double *q_rate, *r;
    double *t, *applied, *u, *command, *z, *p;
    double *w;
    qs_int *iw;
} ekf_t;

/* Python's (a + pi) % (2 pi) - pi: the remainder takes the sign of the divisor. */
static double wrap_angle(double a)
{
    const double period = 2.0 * M_PI;
    double mod = fmod(a + M_PI, period);
    if (mod != 0.0 && mod < 0.0)
        mod += period;
    return mod - M_PI;
}

/* controllers.attitude.quat_wxyz_to_euler_zyx */
static void quat_to_euler(const double *q, double *euler)
{
    const double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    const double w = q[0] / n, x = q[1] / n, y = q[2] / n, z = q[3] / n;
    double s = 2.0 * (w * y - z * x);
    s = s > 1.0 ? 1.0 : (s < -1.0 ? -1.0 : s);
    euler[0] = atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
    euler[1] = asin(s);
    euler[2] = atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
}

/* P <- A P A^T + diag(q dt), A = dz+/dz, skipping A's structural zeros. */
static void propagate_covariance(const ekf_t *e, const double *at, double dt)
{
    const int nz = e->nz;
    double m[NZ_MAX * NZ_MAX], out[NZ_MAX * NZ_MAX];
    /* at is A^T row-major (CasADi's column-major A). m = P A^T: row i of m = P_i. A^T. */
    memset(m, 0, sizeof(double) * nz * nz);
    for (int i = 0; i < nz; ++i)
        for (int k = 0; k < nz; ++k) {
            const double a = e->p[i * nz + k];
            if (a == 0.0)
                continue;
            for (int j = 0; j < nz; ++j)
                m[i * nz + j] += a * at[k * nz + j];
        }
    /* out = A m: out_ij = sum_k A_ik m_kj = sum_k at_ki m_kj */
    memset(out, 0, sizeof(double) * nz * nz);
    for (int k = 0; k < nz; ++k)
        for (int i = 0; i < nz; ++i) {
            const double a = at[k * nz + i];
            if (a == 0.0)
                continue;
            for (int j = 0; j < nz; ++j)
                out[i * nz + j] += a * m[k * nz + j];
        }
    for (int i = 0; i < nz; ++i)
        out[i * nz + i] += e->q_rate[i] * dt;
    memcpy(e->p, out, sizeof(double) * nz * nz);
}

static void predict_to(const ekf_t *e, double t_s)
{
    const int nz = e->nz;
    double dt = t_s - *e->t, z_next[NZ_MAX], at[NZ_MAX * NZ_MAX];
    if (dt <= 1e-12)
        return;
    if (e->tau > 0.0) {
        /* Nominal lag: the interval's mean applied wrench (exact for a first-order lag). */
        const double decay = exp(-dt / e->tau);
        for (int i = 0; i < 4; ++i) {
            const double gap = e->applied[i] - e->command[i];
            e->u[i] = e->command[i] + gap * e->tau / dt * (1.0 - decay);
            e->applied[i] = e->command[i] + gap * decay;
        }
    }
    const double *arg[3] = {e->z, e->u, &dt};
    double *res[2] = {z_next, at};
    ekf_predict(arg, res, e->iw, e->w, 0);
    memcpy(e->z, z_next, sizeof(double) * nz);
    propagate_covariance(e, at, dt);
    *e->t = t_s;
    if (e->tau > 0.0)
        memcpy(e->u, e->applied, sizeof(double) * 4);
}

/* Rows of one sample: its Jacobian (3 x nz, row-major into h) and innovation. */
static void sample_rows(const ekf_t *e, int kind, const double *value, double delta, double *h,
                        double *innovation)
{
    const int nz = e->nz;
    double model[3], ht[3 * NZ_MAX], euler[3];
    const double *arg[2] = {e->z, kind == ACCEL ? e->u : &delta};
    double *res[2] = {model, ht};
    if (kind == GYRO) {
        memset(h, 0, sizeof(double) * 3 * nz);
        for (int i = 0; i < 3; ++i) {
            h[i * nz + 9 + i] = 1.0;
            innovation[i] = value[i] - e->z[9 + i];
        }
        return;
    }
    if (kind == ACCEL)
        ekf_accel(arg, res, e->iw, e->w, 0);
    else if (kind == TRACKER_POS)
        ekf_pos(arg, res, e->iw, e->w, 0);
    else
        ekf_att(arg, res, e->iw, e->w, 0);
    /* ht is CasADi's column-major (3, nz) H. */
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < nz; ++j)
            h[i * nz + j] = ht[j * 3 + i];
    if (kind == TRACKER_QUAT) {
        quat_to_euler(value, euler);
        for (int i = 0; i < 3; ++i)
            innovation[i] = wrap_angle(euler[i] - model[i]);
    } else {
        for (int i = 0; i < 3; ++i)
            innovation[i] = value[i] - model[i];
    }
}

/* Cholesky S = L L^T in place (lower triangle); S is SPD (H P H^T + R, R > 0). */
static void cholesky(double *s, int m)
{
    for (int j = 0; j < m; ++j) {
        double d = s[j * m + j];
        for (int k = 0; k < j; ++k)
            d -= s[j * m + k] * s[j * m + k];
        d = sqrt(d);
        s[j * m + j] = d;
        for (int i = j + 1; i < m; ++i) {
            double v = s[i * m + j];
            for (int k = 0; k < j; ++k)
                v -= s[i * m + k] * s[j * m + k];
            s[i * m + j] = v / d;
        }
    }
}

/* x <- S^-1 x with S = L L^T. */
static void cholesky_solve(const double *l, int m, double *x)
{
    for (int i = 0; i < m; ++i) {
        double v = x[i];
        for (int k = 0; k < i; ++k)
            v -= l[i * m + k] * x[k];
        x[i] = v / l[i * m + i];
    }
    for (int i = m - 1; i >= 0; --i) {
        double v = x[i];
        for (int k = i + 1; k < m; ++k)
            v -= l[k * m + i] * x[k];
        x[i] = v / l[i * m + i];
    }
}

/* Joseph form P <- (I - K H) P (I - K H)^T + K R K^T, using the sparsity of I - K H (an
 * identity except in the columns H touches). */
static void joseph(const ekf_t *e, const double *h, const double *k, const double *rv, int m)
{
    const int nz = e->nz;
    double ikh[NZ_MAX * NZ_MAX], t[NZ_MAX * NZ_MAX];
    int cols[NZ_MAX], nc = 0;
    for (int j = 0; j < nz; ++j) {
        int used = 0;
        for (int r = 0; r < m; ++r)
            used |= h[r * nz + j] != 0.0;
        if (used)
            cols[nc++] = j;
    }
    for (int i = 0; i < nz; ++i) {
        for (int j = 0; j < nz; ++j)
            ikh[i * nz + j] = i == j ? 1.0 : 0.0;
        for (int c = 0; c < nc; ++c) {
            const int j = cols[c];
            double v = 0.0;
            for (int r = 0; r < m; ++r)
                v += k[i * m + r] * h[r * nz + j];
            ikh[i * nz + j] -= v;
        }
    }
    /* t = (I - K H) P: row i of t = sum over the nonzeros ikh_ij of ikh_ij P_j. */
    memset(t, 0, sizeof(double) * nz * nz);
    for (int i = 0; i < nz; ++i)
        for (int j = 0; j < nz; ++j) {
            const double a = ikh[i * nz + j];
            if (a == 0.0)
                continue;
            for (int c = 0; c < nz; ++c)
                t[i * nz + c] += a * e->p[j * nz + c];
        }
    for (int i = 0; i < nz; ++i)
        for (int j = 0; j < nz; ++j) {
            double v = 0.0;
            for (int c = 0; c < nz; ++c)
                v += t[i * nz + c] * ikh[j * nz + c];
            for (int r = 0; r < m; ++r)
                v += k[i * m + r] * rv[r] * k[j * m + r];
            e->p[i * nz + j] = v;
        }
}

/* One Kalman update with the m stacked rows h (m x nz), innovation nu and variances rv. */
static void kalman(const ekf_t *e, const double *h, const double *nu, const double *rv, int m)
{
    const int nz = e->nz;
    double ph[NZ_MAX * MAX_ROWS], s[MAX_ROWS * MAX_ROWS], k[NZ_MAX * MAX_ROWS];
    for (int i = 0; i < nz; ++i)
        for (int r = 0; r < m; ++r) {
            double v = 0.0;
            for (int c = 0; c < nz; ++c)
                v += e->p[i * nz + c] * h[r * nz + c];
            ph[i * m + r] = v;
        }
    for (int r = 0; r < m; ++r)
        for (int q = 0; q < m; ++q) {
            double v = r == q ? rv[r] : 0.0;
            for (int c = 0; c < nz; ++c)
                v += h[r * nz + c] * ph[c * m + q];
            s[r * m + q] = v;
        }
    cholesky(s, m);
    /* K = P H^T S^-1, row by row (S symmetric). */
    for (int i = 0; i < nz; ++i) {
        memcpy(k + i * m, ph + i * m, sizeof(double) * m);
        cholesky_solve(s, m, k + i * m);
    }
    for (int i = 0; i < nz; ++i) {
        double v = 0.0;
        for (int r = 0; r < m; ++r)
            v += k[i * m + r] * nu[r];
        e->z[i] += v;
    }
    joseph(e, h, k, rv, m);
}

/* Stack the rows of samples [first, last) (one timestamp) and correct. */
static void correct(const ekf_t *e, const double *times, const int *kinds,
                    const double *const *values, int first, int last)
{
    const int nz = e->nz;
    double h[MAX_ROWS * NZ_MAX], nu[MAX_ROWS], rv[MAX_ROWS];
    double delta = e->compensate != 0.0 ? *e->t - times[first] : 0.0;
    if (delta < 0.0)
        delta = 0.0;
    int m = 0;
    for (int i = first; i < last; ++i) {
        sample_rows(e, kinds[i], values[i], delta, h + m * nz, nu + m);
        for (int r = 0; r < 3; ++r)
            rv[m + r] = e->r[kinds[i]];
        m += 3;
    }
    kalman(e, h, nu, rv, m);
}

int quadsim_ekf_update(int nz, const double *cfg, double *st, double t_s, int n,
                       const double *times, const int *kinds, const double *values, double *w,
                       qs_int *iw)
{
    if (nz > NZ_MAX)
        return -2;
    const ekf_t e = {nz, cfg[0], cfg[1], cfg + 2, cfg + 2 + nz, st, st + 1, st + 5, st + 9,
                     st + 13, st + 13 + nz, w, iw};
    const double *value_of[256];
    const double *v = values;
    /* Check everything first, so a refused call leaves the state as it was. */
    if (n > 256)
        return -1;
    for (int i = 0, first = 0; i < n; ++i) {
        if (kinds[i] < GYRO || kinds[i] > TRACKER_QUAT)
            return -2;
        value_of[i] = v;
        v += kinds[i] == TRACKER_QUAT ? 4 : 3;
        if (i > first && times[i] != times[first])
            first = i;
        if (3 * (i - first + 1) > MAX_ROWS)
            return -1;
    }
    if (e.tau <= 0.0)
        memcpy(e.u, e.command, sizeof(double) * 4);
    int corrections = 0;
    for (int i = 0; i < n;) {
        int j = i + 1;
        while (j < n && times[j] == times[i])
            ++j;
        predict_to(&e, times[i]);
        correct(&e, times, kinds, value_of, i, j);
        ++corrections;
        i = j;
    }
    predict_to(&e, t_s);
    return corrections;
}
