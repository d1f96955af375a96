/* Natural interval extension of a polynomial with interval coefficients on boxes in [0, inf)^3.
 *
 * The same IEEE-754 double operations, in the same order, as IntervalPoly.natural in
 * enclosure.py (numpy): every + and * rounded to nearest, then the lower end moved one float
 * down and the upper end one float up with nextafter; numpy's NaN-propagating maximum.  So the
 * two paths give bit-identical ends (tested).  Build without FMA contraction or fast-math
 * (-ffp-contract=off), as intervals.py requires of numpy.
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

#define MAXPOW 64

/* nextafter(x, +-INFINITY) by the bit pattern (the same value as C99 nextafter, without the
 * library call): NaN stays NaN, +-inf towards itself stays, +-0 steps to the smallest subnormal,
 * otherwise the magnitude's integer code moves by one. */
static double step(double x, int upward)
{
    uint64_t b;
    if (isnan(x)) return x;
    if (x == 0.0) return upward ? 4.9406564584124654e-324 : -4.9406564584124654e-324;
    if (isinf(x) && ((x > 0) == (upward != 0))) return x;
    memcpy(&b, &x, sizeof b);
    if ((x > 0) == (upward != 0)) ++b; else --b;
    memcpy(&x, &b, sizeof b);
    return x;
}
static double dn(double x) { return step(x, 0); }
static double upw(double x) { return step(x, 1); }
/* numpy.maximum: NaN if either is NaN; the second operand when neither is greater */
static double npmax(double a, double b) { return isnan(a) ? a : (a > b ? a : b); }


/* The natural extension on one box l, h (3 each): ends into *o_lo, *o_hi. */
static void nat_box(const double *l, const double *h, long t, const int *A, const double *clo,
                    const double *chi, const int *maxpow, double *o_lo, double *o_hi)
{
    double plo[3][MAXPOW + 1], phi[3][MAXPOW + 1];
    double acc_lo = 0.0, acc_hi = 0.0;
    long k;
    int j, p;
    for (j = 0; j < 3; ++j) {
        double xl = l[j], xh = h[j];
        plo[j][0] = 1.0;
        phi[j][0] = 1.0;
        for (p = 1; p <= maxpow[j]; ++p) {
            plo[j][p] = npmax(dn(plo[j][p - 1] * xl), 0.0);
            phi[j][p] = upw(phi[j][p - 1] * xh);
        }
    }
    for (k = 0; k < t; ++k) {
        double m_lo = 1.0, m_hi = 1.0, s_lo, s_hi;
        int first = 1;
        for (j = 0; j < 3; ++j) {
            int a = A[3 * k + j];
            if (!a) continue;
            if (first) { m_lo = plo[j][a]; m_hi = phi[j][a]; first = 0; }
            else { m_lo = npmax(dn(m_lo * plo[j][a]), 0.0); m_hi = upw(m_hi * phi[j][a]); }
        }
        if (clo[k] >= 0.0) { s_lo = dn(clo[k] * m_lo); s_hi = upw(chi[k] * m_hi); }
        else if (chi[k] <= 0.0) { s_lo = dn(clo[k] * m_hi); s_hi = upw(chi[k] * m_lo); }
        else { s_lo = dn(clo[k] * m_hi); s_hi = upw(chi[k] * m_hi); }
        acc_lo = dn(acc_lo + s_lo);
        acc_hi = upw(acc_hi + s_hi);
    }
    *o_lo = acc_lo;
    *o_hi = acc_hi;
}

static int pow_ok(const int *maxpow)
{
    int j;
    for (j = 0; j < 3; ++j)
        if (maxpow[j] > MAXPOW || maxpow[j] < 0) return 0;
    return 1;
}

/* lo, hi: n x 3 row-major box corners (0 <= lo <= hi); A: t x 3 exponents; clo, chi: the
 * coefficient intervals; maxpow: 3 largest exponents; out_lo, out_hi: n ends.
 * Returns 0, or -1 when an exponent exceeds MAXPOW (the caller then uses numpy). */
int exo_natural(long n, const double *lo, const double *hi, long t, const int *A,
                const double *clo, const double *chi, const int *maxpow,
                double *out_lo, double *out_hi)
{
    long i;
    if (!pow_ok(maxpow)) return -1;
    for (i = 0; i < n; ++i)
        nat_box(lo + 3 * i, hi + 3 * i, t, A, clo, chi, maxpow, out_lo + i, out_hi + i);
    return 0;
}

/* numpy.minimum (NaN if either is NaN; the second operand when neither is smaller), and the inner
 * max and min of numpy.clip (the same rules, as in numpy's clip loops) */
static double npmin(double a, double b) { return isnan(a) ? a : (a < b ? a : b); }
#define cmax npmax
#define cmin npmin

/* IntervalPoly.enclose on one box l, h: the natural extension of the polynomial intersected with
 * its mean-value form about the box centre, the same operations in the same order as the numpy
 * path.  The polynomial and its derivatives in u1, u2, u3: (t, A, clo, chi, maxpow) at index 0..3 of
 * ts, As, clos, chis, maxpows; use[j] != 0 when the derivative in u_j enters; smear: NULL or 3
 * values, where the derivative in u_j enters and the box has width w_j > 0 smear[j] becomes
 * npmax(smear[j], npmax(|d_lo|, |d_hi|) * w_j) (the split rule's measure). */
static void enc_box(const double *l, const double *h, const long *ts, const int *const *As,
                    const double *const *clos, const double *const *chis, const int *const *maxpows,
                    const int *use, double *o_lo, double *o_hi, double *smear)
{
    double nat_lo, nat_hi, mv_lo, mv_hi, mid[3];
    int j;
    nat_box(l, h, ts[0], As[0], clos[0], chis[0], maxpows[0], &nat_lo, &nat_hi);
    for (j = 0; j < 3; ++j) {
        double width = h[j] - l[j];
        mid[j] = cmin(cmax(l[j] + 0.5 * width, l[j]), h[j]);
    }
    nat_box(mid, mid, ts[0], As[0], clos[0], chis[0], maxpows[0], &mv_lo, &mv_hi);
    for (j = 0; j < 3; ++j) {
        double d_lo, d_hi, w_lo, w_hi, p0, p1, p2, p3, hl, hh;
        if (!use[j]) continue;
        nat_box(l, h, ts[j + 1], As[j + 1], clos[j + 1], chis[j + 1], maxpows[j + 1], &d_lo, &d_hi);
        w_lo = dn(l[j] - mid[j]);
        w_hi = upw(h[j] - mid[j]);
        p0 = d_lo * w_lo; p1 = d_lo * w_hi; p2 = d_hi * w_lo; p3 = d_hi * w_hi;
        hl = npmin(npmin(p0, p1), npmin(p2, p3));
        hh = npmax(npmax(p0, p1), npmax(p2, p3));
        mv_lo = dn(mv_lo + dn(hl));
        mv_hi = upw(mv_hi + upw(hh));
        if (smear && h[j] - l[j] > 0.0) {
            double m = npmax(fabs(d_lo), fabs(d_hi)) * (h[j] - l[j]);
            smear[j] = npmax(smear[j], m);
        }
    }
    *o_lo = npmax(nat_lo, mv_lo);
    *o_hi = npmin(nat_hi, mv_hi);
}

static int polys_ok(const int *const *maxpows, const int *use)
{
    int q;
    for (q = 0; q < 4; ++q)
        if ((q == 0 || use[q - 1]) && !pow_ok(maxpows[q])) return -1;
    return 0;
}

/* IntervalPoly.enclose on n boxes (lo, hi: n x 3 row-major), see enc_box; smear: NULL or n x 3.
 * Returns 0, or -1 when an exponent exceeds MAXPOW. */
int exo_enclose(long n, const double *lo, const double *hi, const long *ts, const int *const *As,
                const double *const *clos, const double *const *chis, const int *const *maxpows,
                const int *use, double *out_lo, double *out_hi, double *smear)
{
    long i;
    if (polys_ok(maxpows, use)) return -1;
    for (i = 0; i < n; ++i)
        enc_box(lo + 3 * i, hi + 3 * i, ts, As, clos, chis, maxpows, use, out_lo + i, out_hi + i,
                smear ? smear + 3 * i : NULL);
    return 0;
}

/* Evaluator.bounds on n boxes in one call: box i belongs to group grp[i]; group g evaluates the
 * polynomials list[first[g]], ..., list[first[g] + count[g] - 1], the first being V and the others
 * the W polynomials.  Polynomial q is packed as exo_enclose's arguments at ts + 4q, As + 4q, ...,
 * has[3q..3q+2] (whether each derivative has terms).  As in the per-group numpy path, the
 * derivative in u_j of a polynomial enters for the boxes of a group when it has terms and some box
 * of the group has width in u_j.  Out: vlo[i] (lower end of V), wup[i] (numpy.maximum of -inf and
 * the W polynomials' upper ends, in list order), smear (NULL or n x 3, zeroed by the caller).
 * work: 3 * n_groups ints.  Returns 0, or -1 when an exponent exceeds MAXPOW. */
int exo_bounds(long n, const double *lo, const double *hi, const long *grp, long n_groups,
               const long *first, const long *count, const long *list, const long *ts,
               const int *const *As, const double *const *clos, const double *const *chis,
               const int *const *maxpows, const int *has, int *work, double *vlo, double *wup,
               double *smear)
{
    long i, g, k;
    int j;
    memset(work, 0, sizeof(int) * 3 * n_groups);
    for (i = 0; i < n; ++i)
        for (j = 0; j < 3; ++j)
            if (hi[3 * i + j] - lo[3 * i + j] > 0.0) work[3 * grp[i] + j] = 1;
    for (g = 0; g < n_groups; ++g)
        for (k = first[g]; k < first[g] + count[g]; ++k) {
            long q = list[k];
            int use[3];
            for (j = 0; j < 3; ++j) use[j] = has[3 * q + j] && work[3 * g + j];
            if (polys_ok(maxpows + 4 * q, use)) return -1;
        }
    for (i = 0; i < n; ++i) {
        const double *l = lo + 3 * i, *h = hi + 3 * i;
        double *sm = smear ? smear + 3 * i : NULL;
        double best = -INFINITY, e_lo, e_hi;
        g = grp[i];
        for (k = first[g]; k < first[g] + count[g]; ++k) {
            long q = list[k];
            int use[3];
            for (j = 0; j < 3; ++j) use[j] = has[3 * q + j] && work[3 * g + j];
            enc_box(l, h, ts + 4 * q, As + 4 * q, clos + 4 * q, chis + 4 * q, maxpows + 4 * q, use,
                    &e_lo, &e_hi, sm);
            if (k == first[g]) vlo[i] = e_lo;
            else best = npmax(best, e_hi);
        }
        wup[i] = best;
    }
    return 0;
}
