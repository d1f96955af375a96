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

/* lo, hi: n x 3 row-major box corners (0 <= lo <= hi); A: t x 3 exponents; clo, chi: the
 * coefficient intervals; maxpow: 3 largest exponents; out_lo, out_hi: n ends.
 * Returns 0, or -1 when an exponent exceeds MAXPOW (the caller then uses numpy). */
int exo_natural(long n, const double *lo, const double *hi, long t, const int *A,
                const double *clo, const double *chi, const int *maxpow,
                double *out_lo, double *out_hi)
{
    double plo[3][MAXPOW + 1], phi[3][MAXPOW + 1];
    long i, k;
    int j, p;
    for (j = 0; j < 3; ++j)
        if (maxpow[j] > MAXPOW || maxpow[j] < 0) return -1;
    for (i = 0; i < n; ++i) {
        double acc_lo = 0.0, acc_hi = 0.0;
        for (j = 0; j < 3; ++j) {
            double xl = lo[3 * i + j], xh = hi[3 * i + j];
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
        out_lo[i] = acc_lo;
        out_hi[i] = acc_hi;
    }
    return 0;
}
