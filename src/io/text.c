/* io/text.c — locale-independent number parsing and token helpers for the text readers.
 * Based on: the C99 strtod contract (correctly rounded decimal conversion, C99 7.20.1.3)
 * applied to tokens pre-checked against the plain decimal grammar, with Clinger's exact
 * fast path (W. D. Clinger, "How to read floating point numbers accurately", PLDI 1990):
 * a mantissa below 2^53 times or over an exact power of ten 10^k, k <= 22, is one
 * correctly rounded IEEE operation. */
#define _XOPEN_SOURCE 700
#include "internal.h"
#include <errno.h>
#include <float.h>
#include <locale.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Longest accepted number token: far beyond the 17 significant digits that identify a
 * double, short enough to live on the stack. */
#define NUM_MAX 400

void svam__text_init(svam__text *s, const void *data, size_t size, const char *name)
{
    const struct lconv *lc = localeconv();
    const char *dp = (lc && lc->decimal_point && lc->decimal_point[0]) ? lc->decimal_point : ".";
    s->p = (const char *)data;
    s->end = s->p + size;
    s->line = 1;
    s->name = name;
    if (strlen(dp) >= sizeof s->dp)
        dp = ".";
    strcpy(s->dp, dp);
}

static int is_digit(char c) { return c >= '0' && c <= '9'; }

/* Length of the prefix of [p,end) matching [+-] digits [. digits] [(e|E) [+-] digits],
 * requiring a digit in the mantissa and in the exponent; 0 if none. */
static size_t decimal_grammar(const char *p, const char *end)
{
    const char *q = p;
    int mant = 0;
    if (q < end && (*q == '+' || *q == '-'))
        q++;
    while (q < end && is_digit(*q))
        q++, mant = 1;
    if (q < end && *q == '.') {
        q++;
        while (q < end && is_digit(*q))
            q++, mant = 1;
    }
    if (!mant)
        return 0;
    if (q < end && (*q == 'e' || *q == 'E')) {
        const char *e = q + 1;
        int exp = 0;
        if (e < end && (*e == '+' || *e == '-'))
            e++;
        while (e < end && is_digit(*e))
            e++, exp = 1;
        if (!exp)
            return 0;
        q = e;
    }
    return (size_t)(q - p);
}

/* Clinger's fast path on a grammar-checked token; 0 if it does not apply. */
static int fast_decimal(const char *p, const char *end, double *out)
{
    static const double pow10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                     1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                     1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
    uint64_t m = 0;
    int digits = 0, neg = 0, exp10 = 0, eneg = 0, e = 0;
    double x;
#if !defined(FLT_EVAL_METHOD) || FLT_EVAL_METHOD != 0
    return 0; /* excess precision (x87) would round twice */
#endif
    if (*p == '+' || *p == '-')
        neg = *p++ == '-';
    for (; p < end && is_digit(*p); p++) {
        if (m == 0 && *p == '0')
            continue; /* leading zeros are not significant */
        if (++digits > 15)
            return 0;
        m = m * 10 + (uint64_t)(*p - '0');
    }
    if (p < end && *p == '.')
        for (p++; p < end && is_digit(*p); p++) {
            exp10--;
            if (m == 0 && *p == '0')
                continue;
            if (++digits > 15)
                return 0;
            m = m * 10 + (uint64_t)(*p - '0');
        }
    if (p < end) { /* exponent: the grammar guarantees [eE][+-]?digits */
        p++;
        if (*p == '+' || *p == '-')
            eneg = *p++ == '-';
        for (; p < end; p++) {
            if (e > 1000)
                return 0;
            e = e * 10 + (*p - '0');
        }
        exp10 += eneg ? -e : e;
    }
    if (m == 0) {
        *out = neg ? -0.0 : 0.0;
        return 1;
    }
    if (exp10 < -22 || exp10 > 22)
        return 0;
    x = (double)m; /* exact: m < 10^15 < 2^53 */
    x = exp10 < 0 ? x / pow10[-exp10] : x * pow10[exp10];
    *out = neg ? -x : x;
    return 1;
}

int svam__parse_double(const svam__text *s, const char *tok, size_t len, double *out)
{
    char buf[NUM_MAX + 16];
    size_t i, k = 0, dpl = strlen(s->dp);
    char *endp;
    double x;
    if (len > NUM_MAX)
        return SVAM__NUM_TOO_LONG;
    if (len == 0)
        return SVAM__NUM_SYNTAX; /* the grammar would match it, the fast path would read on */
    if (decimal_grammar(tok, tok + len) != len)
        return svam__is_nonfinite_word(tok, len) ? SVAM__NUM_NONFINITE : SVAM__NUM_SYNTAX;
    if (!out)
        return SVAM__NUM_OK; /* checked, value not wanted */
    if (fast_decimal(tok, tok + len, out))
        return SVAM__NUM_OK;
    /* strtod reads the locale's decimal point: translate ours to it. */
    for (i = 0; i < len; i++) {
        if (tok[i] == '.') {
            memcpy(buf + k, s->dp, dpl);
            k += dpl;
        } else {
            buf[k++] = tok[i];
        }
    }
    buf[k] = '\0';
    errno = 0;
    x = strtod(buf, &endp);
    if (endp != buf + k)
        return SVAM__NUM_SYNTAX;
    if (!isfinite(x))
        return SVAM__NUM_NONFINITE;
    *out = x;
    return SVAM__NUM_OK;
}

static char lower(char c) { return (c >= 'A' && c <= 'Z') ? (char)(c - 'A' + 'a') : c; }

int svam__token_is(const char *tok, size_t len, const char *kw)
{
    size_t i;
    for (i = 0; i < len; i++)
        if (kw[i] == '\0' || lower(tok[i]) != kw[i])
            return 0;
    return kw[len] == '\0';
}

int svam__is_nonfinite_word(const char *tok, size_t len)
{
    if (len > 0 && (tok[0] == '+' || tok[0] == '-'))
        tok++, len--;
    if (len >= 3 && svam__token_is(tok, 3, "nan"))
        return len == 3 || tok[3] == '(';
    return svam__token_is(tok, len, "inf") || svam__token_is(tok, len, "infinity") ||
           svam__token_is(tok, len, "1.#inf") || svam__token_is(tok, len, "1.#qnan") ||
           svam__token_is(tok, len, "1.#ind");
}

void svam__token_show(const char *tok, size_t len, char out[40])
{
    size_t i, n = len > 24 ? 24 : len;
    for (i = 0; i < n; i++) {
        unsigned char c = (unsigned char)tok[i];
        out[i] = (c >= 0x20 && c < 0x7f && c != '\'') ? (char)c : '?';
    }
    if (len > n) {
        memcpy(out + n, "...", 3);
        n += 3;
    }
    out[n] = '\0';
}

int svam__format_double(char *buf, double x)
{
    const struct lconv *lc = localeconv();
    const char *dp = (lc && lc->decimal_point) ? lc->decimal_point : ".";
    int n = snprintf(buf, 32, "%.17g", x);
    if (strcmp(dp, ".") != 0 && dp[0]) {
        /* %g never groups digits, so the only non-ASCII-number text is the point. */
        char *at = strstr(buf, dp);
        if (at) {
            size_t dpl = strlen(dp);
            *at = '.';
            memmove(at + 1, at + dpl, strlen(at + dpl) + 1);
            n -= (int)(dpl - 1);
        }
    }
    return n;
}

int svam__has_extension(const char *path, const char *ext)
{
    size_t n, e;
    if (!path)
        return 0;
    n = strlen(path);
    e = strlen(ext);
    return n > e && svam__token_is(path + n - e, e, ext);
}

void svam__errno_text(int err, char *buf, size_t size)
{
    if (strerror_r(err, buf, size) != 0)
        snprintf(buf, size, "error %d", err);
}
