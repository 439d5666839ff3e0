/* Single-shooting sensitivities of the NMPC's real-time iteration, the hot loop in C.
 *
 * Called once per Gauss-Newton iteration by controllers/nmpc/sensitivities.py
 * (``Sensitivities``), which also holds the numpy version of the same loop and documents the
 * layout. s: (n + 1) slabs of (nx + nu) x nv, row-major; slab k holds S_k = dx_k/dU on its
 * first nx rows (S_0 = 0). g: n matrices G_k = [A_k B_k], nx x (nx + nu), row-major.
 * lo[k]: first column of the block applied at step k; columns from lo[k] + nu on are zero in
 * S_{k+1} and are neither read nor written. The block's own columns get B_k added directly
 * (its selector E_j is one identity block, so no product is spent on it). Then
 * J (nw x nref x nv) = w * S[first + 1 + i][:nref] and Jc (n x nb x nv) = S[k + 1][bidx].
 */
#include <string.h>
void quadsim_propagate(int n, int nx, int nu, int nv, const double *g, double *s, const int *lo,
                       int nref, int first, int nw, const double *w, double *j,
                       int nb, const int *bidx, double *jc)
{
    const int rs = nx + nu;
    for (int k = 0; k < n; ++k) {
        const double *gk = g + (long)k * nx * rs;
        const double *in = s + (long)k * rs * nv;
        double *out = s + (long)(k + 1) * rs * nv;
        const int l = lo[k], h = l + nu;
        for (int r = 0; r < nx; ++r) {
            double *o = out + (long)r * nv;
            const double *gr = gk + r * rs;
            memset(o, 0, sizeof(double) * h);
            for (int i = 0; i < nx; ++i) {
                const double a = gr[i];
                if (a == 0.0)
                    continue;
                const double *src = in + (long)i * nv;
                for (int c = 0; c < h; ++c)
                    o[c] += a * src[c];
            }
            for (int u = 0; u < nu; ++u)
                o[l + u] += gr[nx + u];
        }
    }
    for (int st = 0; st < nw; ++st) {
        const double *slab = s + (long)(first + 1 + st) * rs * nv;
        for (int r = 0; r < nref; ++r) {
            const double ww = w[st * nref + r];
            const double *src = slab + (long)r * nv;
            double *dst = j + ((long)st * nref + r) * nv;
            for (int c = 0; c < nv; ++c)
                dst[c] = ww * src[c];
        }
    }
    for (int k = 0; k < n; ++k)
        for (int b = 0; b < nb; ++b)
            memcpy(jc + ((long)k * nb + b) * nv, s + (long)(k + 1) * rs * nv + (long)bidx[b] * nv,
                   sizeof(double) * nv);
}
