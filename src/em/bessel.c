/* em/bessel.c — the Hankel function H0^(2) = J0 − iY0 for the 2D Green's function.
 * Based on: the ascending series of J0 and Y0 and Hankel's asymptotic expansion
 * (Abramowitz & Stegun 9.1.12, 9.1.13, 9.2.5–9.2.10). */
#include "em/internal.h"
#include <math.h>

/* Below this argument the series (long double: the terms' cancellation costs about
 * x / ln 10 digits of its 19); above it the asymptotic terms fall below 1e-16. */
#define EM_BESSEL_SWITCH 20.0

static void series(double xd, double *j0, double *y0)
{
    const long double gamma_e = 0.57721566490153286060651209008240243L;
    const long double pi = 3.14159265358979323846264338327950288L;
    long double x = xd, q = x * x / 4, term = 1, sj = 1, sy = 0, hk = 0;
    int k;
    for (k = 1; k < 200; k++) {
        term *= -q / ((long double)k * k);
        hk += 1.0L / k;
        sj += term;
        sy -= term * hk; /* (−1)^(k+1) H_k q^k/(k!)² */
        if (fabsl(term) * (1 + hk) < 1e-22L * (fabsl(sj) + 1e-30L) && k > 2 * q)
            break;
    }
    *j0 = (double)sj;
    *y0 = (double)((2 / pi) * ((logl(x / 2) + gamma_e) * sj + sy));
}

static void asymptotic(double x, double *j0, double *y0)
{
    const double pi = 3.14159265358979323846;
    /* a_k = (−1)^k (1·3·…(2k−1))² / (k! 8^k);
     * P = Σ(−1)^k a_2k / x^2k, Q = Σ(−1)^k a_2k+1 / x^2k+1 */
    double p = 0, q = 0, a = 1, last = 1e300, chi, amp;
    int k;
    for (k = 0; k < 60; k++) {
        double t = a / pow(x, k); /* a_k / x^k */
        if (fabs(t) > last)
            break;                /* the series starts diverging: stop at its smallest term */
        last = fabs(t);
        if (k % 2 == 0)
            p += (k / 2 % 2 ? -1 : 1) * t;
        else
            q += ((k - 1) / 2 % 2 ? -1 : 1) * t;
        a *= -(double)(2 * k + 1) * (2 * k + 1) / ((k + 1) * 8.0);
        if (last < 1e-17)
            break;
    }
    chi = x - pi / 4;
    amp = sqrt(2 / (pi * x));
    *j0 = amp * (p * cos(chi) - q * sin(chi));
    *y0 = amp * (p * sin(chi) + q * cos(chi));
}

void svam_em_hankel2_0(double x, double out[2])
{
    double j0, y0;
    if (!(x > 0)) {
        out[0] = x == 0 ? 1 : NAN;
        out[1] = x == 0 ? INFINITY : NAN;
        return;
    }
    if (x < EM_BESSEL_SWITCH)
        series(x, &j0, &y0);
    else
        asymptotic(x, &j0, &y0);
    out[0] = j0;
    out[1] = -y0;
}
