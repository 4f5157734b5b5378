/* result.csv's numbers, fast: '%.12g' of each double, byte-identical to Python's
 * '%.12g' % v (what numpy.savetxt(fmt="%.12g") writes), at a fraction of snprintf's cost.
 *
 * Python and glibc both print the correctly rounded decimal (round half to even on an exact
 * tie); they differ only for a NaN with the sign bit set, which glibc prints "-nan" and
 * Python "nan". So the output is specified by the exact value of the double, and this file
 * produces it in two ways:
 *
 * - the digit generator (fast12): 12 significant digits from one or two floating-point
 *   operations with exact powers of ten and a proof that the rounding is the correct one,
 *   written in %g's layout by hand;
 * - snprintf("%.12g") for every value where that proof does not hold (near a rounding tie,
 *   decimal exponents outside [-33, 55], subnormals, a compiler without strict double
 *   evaluation). Fallbacks are rare (about 1 value in 2,000 of random digits, 3 of the
 *   16,828 values of a paper run's result.csv; see fc_path), so their 0.3 us do not matter.
 *
 * No state: the two lookup tables are read-only. */

#include <float.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "csv_format.h"

#define API __attribute__((visibility("default")))

/* GCC and Clang inline a fixed-size __builtin_memcpy even under -fno-builtin (which only
 * stops plain memcpy being treated as the builtin); elsewhere this is a call. */
#if defined(__GNUC__)
#define COPY(dst, src, n) __builtin_memcpy((dst), (src), (n))
#else
#define COPY(dst, src, n) memcpy((dst), (src), (n))
#endif

/* The proof below needs every double operation rounded once to double: true with SSE2
 * (x86-64), ARM64 and the like (FLT_EVAL_METHOD 0), not with the x87 (1 or 2). There,
 * everything goes to snprintf: slow, still right. */
#if defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD == 0
#define FC_FAST 1
#else
#define FC_FAST 0
#endif

/* ---- The digit generator --------------------------------------------------------------
 *
 * round() is to the nearest integer, ties to even. Let X > 0 be a normal double. Its %.12g digits are D = round(X * 10^(11 - E)) with E the
 * decimal exponent floor(log10 X), so that 10^11 <= D <= 10^12; D = 10^12 (X rounds up to
 * the next power of ten) is written as 10^11 with exponent E + 1. Define
 *     F(e) = round(X * 10^(11 - e)),   non-increasing in e.
 * Then the answer is (F(e), e) for the smallest e with F(e) < 10^12:
 *   - for e <= E - 1, X * 10^(11 - e) >= 10 * 10^11, so F(e) >= 10^12;
 *   - if F(E) < 10^12 the answer is (F(E), E);
 *   - else X * 10^(11 - E) >= 10^12 - 1/2, so X * 10^(10 - E) >= 10^11 - 1/20 (and < 10^11),
 *     F(E + 1) = 10^11, and (10^11, E + 1) is the answer.
 * The search starts at an estimate of E and moves by one:
 *   - F(e) >= 10^12: e is too small, e + 1;
 *   - F(e) < 10^11: then X * 10^(11 - e) < 10^11 - 1/2, so F(e - 1) < 10^12 - 5: e - 1;
 *   - 10^11 < F(e) < 10^12: then X * 10^(12 - e) >= 10^12 + 5, F(e - 1) >= 10^12: done;
 *   - F(e) = 10^11: F(e - 1) decides: if it is < 10^12, (F(e - 1), e - 1) is the answer
 *     (and F(e - 1) >= 10^12 - 5), else (10^11, e). Known to be >= 10^12 if we came up.
 * The moves never reverse: after F(e) >= 10^12, X * 10^(10 - e) >= 10^11 - 1/20, so
 * F(e + 1) >= 10^11; after F(e) < 10^11, F(e - 1) < 10^12 (above). The code returns 0
 * (snprintf) if they did, or after four steps: the estimate is within one of the answer,
 * and a start two off either way still ends in four (tests/test_csv_format.py tries both).
 *
 * Computing F(e) exactly. Let k = 11 - e and Y = X * 10^k (exact, real). The powers
 * 10^0 .. 10^22 are exact doubles (5^22 < 2^53). For |k| <= 22 the program computes
 * y = fl(X * 10^k) (k >= 0) or fl(X / 10^-k) (k < 0), one correctly rounded operation; for
 * 22 < |k| <= 44 two of them, fl(fl(X * 10^22) * 10^(k - 22)) or the same with divisions
 * (no overflow nor underflow: the intermediate is within a factor 10^22 of Y, and the
 * search only asks for Y between about 10^9 and 10^14).
 *   - If y >= 10^12: the relative error is at most 2u + u^2 (u = 2^-53), so
 *     Y >= 10^12 (1 - 3u) > 10^12 - 1/2 and F(e) >= 10^12. Nothing else is needed.
 *   - Else y < 10^12 < 2^40, so Y < 2^40 and the last rounding errs by at most
 *     ulp/2 <= 2^-14. With two roundings the first adds its relative error u times Y,
 *     below 2^-53 * 2^40 (1 + 2^-50) ~ 2^-13: |y - Y| <= 3 * 2^-14 < 2^-12 in all cases.
 *     y's integer and fractional parts n = floor(y), f = y - n are exact (f is the low part
 *     of y's significand; for y >= 1 f - 1/2 is exact too, and for y < 1 only n = 0 < 10^11
 *     matters). If |f - 1/2| >= 2^-12, no half-integer lies between y and Y, so
 *     round(Y) = n + (f > 1/2) = F(e). Otherwise (an exact tie or too near one to tell,
 *     about 1 value in 2,000 of random digits) the value goes to snprintf. The bound is
 *     nearly tight: with 2^-13, two-rounding values such as 8.111417532715e+47 come out wrong.
 * The estimate of E only has to be near: floor(log10 2^e2) from the binary exponent e2,
 * plus one if X >= 10^(that + 1) (a table of rounded powers); the search corrects it. */

#define TIE_MARGIN (1.0 / 4096.0) /* 2^-12, the bound above */
#define P12 1000000000000.0       /* 10^12 */

static double scaled(double x, int k)
{
    static const double p10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                   1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                   1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
    if (k >= 0)
        return k <= 22 ? x * p10[k] : (x * p10[22]) * p10[k - 22];
    k = -k;
    return k <= 22 ? x / p10[k] : (x / p10[22]) / p10[k - 22];
}

/* F(e) into *d, or 10^12 when F(e) >= 10^12 for certain; 0 on a near tie or |k| > 44. */
static int digits_at(double x, int e, uint64_t *d)
{
    double y, g;
    int64_t n;
    if (e < -33 || e > 55) /* |k| > 44 */
        return 0;
    y = scaled(x, 11 - e);
    if (y >= P12) {
        *d = 1000000000000ULL;
        return 1;
    }
    n = (int64_t)y; /* 0 <= y < 10^12: a signed conversion is one instruction */
    g = (y - (double)n) - 0.5;
    /* & not &&: one predictable branch, where the signs of random digits would mispredict */
    if ((g > -TIE_MARGIN) & (g < TIE_MARGIN))
        return 0;
    *d = (uint64_t)n + (g > 0.0);
    return 1;
}

/* The search above from e: the 12 digits D (10^11 <= D < 10^12) and decimal exponent of
 * x > 0 (normal); 0 if the proof does not cover x (a near tie, |k| > 44) or the start was
 * too far off (more than two from the answer). */
static int search(double x, int e, uint64_t *digits, int *exponent)
{
    int step, came_up = 0, came_down = 0;
    uint64_t d, d2;
    for (step = 0; step < 4; step++) {
        if (!digits_at(x, e, &d))
            return 0;
        if (d >= 1000000000000ULL) {
            if (came_down)
                return 0; /* cannot happen (see above); keeps the loop honest */
            e++;
            came_up = 1;
            continue;
        }
        if (d < 100000000000ULL) {
            if (came_up)
                return 0; /* cannot happen either */
            e--;
            came_down = 1;
            continue;
        }
        if (d == 100000000000ULL && !came_up) {
            if (!digits_at(x, e - 1, &d2))
                return 0;
            if (d2 < 1000000000000ULL) {
                d = d2;
                e--;
            }
        }
        *digits = d;
        *exponent = e;
        return 1;
    }
    return 0;
}

/* The digits and exponent of x > 0 (normal, ``bits`` its bits) by the search from an
 * estimate; 0 if the proof does not cover x. */
static int fast12(double x, uint64_t bits, uint64_t *digits, int *exponent)
{
    /* 10^-33 .. 10^56 rounded to double: only for the estimate, so inexact ones are harmless */
    static const double ten[90] = {
        1e-33, 1e-32, 1e-31, 1e-30, 1e-29, 1e-28, 1e-27, 1e-26,
        1e-25, 1e-24, 1e-23, 1e-22, 1e-21, 1e-20, 1e-19, 1e-18,
        1e-17, 1e-16, 1e-15, 1e-14, 1e-13, 1e-12, 1e-11, 1e-10,
        1e-9, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2,
        1e-1, 1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6,
        1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14,
        1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
        1e23, 1e24, 1e25, 1e26, 1e27, 1e28, 1e29, 1e30,
        1e31, 1e32, 1e33, 1e34, 1e35, 1e36, 1e37, 1e38,
        1e39, 1e40, 1e41, 1e42, 1e43, 1e44, 1e45, 1e46,
        1e47, 1e48, 1e49, 1e50, 1e51, 1e52, 1e53, 1e54,
        1e55, 1e56};
    int e, e2;
    if (!FC_FAST)
        return 0;
    /* x in [2^e2, 2^(e2+1)): floor(log10 x) is e or e + 1 for e = floor(e2 log10 2), here
     * with 1233 / 4096 for log10 2 (off by 0.005 at most over doubles; the search corrects
     * that) and an offset to floor a positive number; then one comparison with 10^(e+1) */
    e2 = (int)((bits >> 52) & 0x7ff) - 1023;
    e = ((e2 * 1233 + 4096 * 1000) >> 12) - 1000;
    if (e < -33 || e > 55)
        return 0;
    e += x >= ten[e + 1 + 33];
    return search(x, e, digits, exponent);
}

/* ---- Layout ---------------------------------------------------------------------------
 * %g with precision P = 12 and decimal exponent E of the rounded value: fixed notation when
 * -4 <= E < 12, else d.ddde+XX (at least two exponent digits); trailing zeros of the
 * fraction and a bare '.' are dropped. */

/* The digits as bytes, without a division nor a table: the "SWAR" way (several small
 * numbers in the lanes of one 64-bit integer, all split at once). A lane holding v < 10^4
 * is split into v / 100 and v % 100 by (v * 10486) >> 20, exact for v < 43,699; a lane
 * holding v < 100 into v / 10 and v % 10 by (v * 103) >> 10, exact for v < 179. No lane's
 * product reaches the next lane (10^4 * 10486 < 2^27 in 32-bit lanes, 100 * 103 < 2^14 in
 * 16-bit ones), and the masks drop the bits that the next lane's product shifts into a lane. The result holds one digit
 * (0..9) per byte, the first digit in the lowest byte: in memory order on a little-endian
 * machine (and byte-swapped on a big-endian one, below). */

/* v < 10^8 as 8 digit values (0..9), one a byte, the first in the low byte. */
static uint64_t digits8(uint32_t v)
{
    uint32_t hi = v / 10000u; /* a multiplication and a shift */
    uint64_t x = hi | ((uint64_t)(v - hi * 10000u) << 32);      /* 4 + 4 digits */
    uint64_t q = ((x * 10486u) >> 20) & 0x0000007F0000007FULL;  /* the first two of each */
    x = q | ((x - q * 100u) << 16);                              /* 2 + 2 + 2 + 2 */
    q = ((x * 103u) >> 10) & 0x000F000F000F000FULL;              /* the tens of each */
    return q | ((x - q * 10u) << 8);                             /* 1 a byte */
}

/* v < 10^4 as 4 digit values, one a byte, the first in the low byte. */
static uint32_t digits4(uint32_t v)
{
    uint32_t q = (v * 10486u) >> 20;
    uint32_t x = q | ((v - q * 100u) << 16);
    q = ((x * 103u) >> 10) & 0x000F000Fu;
    return q | ((x - q * 10u) << 8);
}

/* The length in bytes of w != 0: the index of its highest nonzero byte, plus one. */
static int byte_len(uint64_t w)
{
#if defined(__GNUC__)
    return 8 - __builtin_clzll(w) / 8;
#else
    int n = 8;
    while (!(w >> 56)) {
        w <<= 8;
        n--;
    }
    return n;
#endif
}

/* Stores a word's bytes low first (memory order of the digits). */
static void store8(char *p, uint64_t w)
{
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    COPY(p, &w, 8);
#else
    int i;
    for (i = 0; i < 8; i++, w >>= 8)
        p[i] = (char)(w & 0xff);
#endif
}

#define ASCII0 0x3030303030303030ULL /* '0' in every byte */

/* Two digits of 0..99 (the exponent). */
static void put_pair(char *p, uint32_t v)
{
    uint32_t t = (v * 103u) >> 10;
    p[0] = (char)('0' + t);
    p[1] = (char)('0' + (v - t * 10u));
}

/* The value -1^neg * d * 10^(e - 11) at p, in %.12g's layout; returns the end. Writes up to
 * 17 bytes past what it keeps (fixed-size stores): the field's FC_FIELD_MAX bytes hold them.
 *
 * The 12 digits stay in two registers, lo (the first 8, as text) and hi (the last 4, then
 * '0's), and go to p by 8-byte stores only, shifted in the registers where the layout
 * needs: a 16-byte read of digits just written by narrower stores (a buffer on the stack)
 * cannot be forwarded from the store queue and waits for them, which cost about a third
 * of the time per value. */
static char *put_digits(char *p, uint64_t d, int e, int neg)
{
    uint32_t top = (uint32_t)(d / 100000000u); /* the first 4 digits, >= 1000 */
    uint32_t w4 = digits4(top);
    uint64_t w8 = digits8((uint32_t)(d - (uint64_t)top * 100000000u));
    /* the significant digits: up to the last nonzero one (the first digit is nonzero) */
    int nd = w8 ? 4 + byte_len(w8) : byte_len(w4);
    uint64_t lo = (uint64_t)w4 | (w8 << 32) | ASCII0;
    uint64_t hi = (w8 >> 32) | ASCII0;
    *p = '-';
    p += neg;
    if (e >= 0 && e < 12) { /* ddd.ddd: e + 1 integer digits */
        int s = e + 1;
        store8(p, lo);
        store8(p + 8, hi);
        if (nd <= s)
            return p + s;
        p[s] = '.';
        if (s < 8) { /* the digits from s on: the 16 bytes shifted down by s */
            store8(p + s + 1, (lo >> (8 * s)) | (hi << (64 - 8 * s)));
            store8(p + s + 9, hi >> (8 * s));
        } else {
            store8(p + s + 1, hi >> (8 * (s - 8)));
        }
        return p + nd + 1;
    }
    if (e < 0 && e >= -4) { /* 0.000ddd: -e - 1 zeros after the point */
        COPY(p, "0.000000", 8);
        store8(p + 1 - e, lo);
        store8(p + 9 - e, hi);
        return p + 1 - e + nd;
    }
    p[0] = (char)(lo & 0xff); /* d.ddde+XX */
    if (nd > 1) {
        p[1] = '.';
        store8(p + 2, (lo >> 8) | (hi << 56));
        store8(p + 10, hi >> 8);
        p += nd + 1;
    } else {
        p += 1;
    }
    *p++ = 'e';
    *p = '+';
    if (e < 0) {
        *p = '-';
        e = -e;
    }
    p++;
    if (e >= 100) {
        *p++ = (char)('0' + e / 100);
        e %= 100;
    }
    put_pair(p, (uint32_t)e);
    return p + 2;
}

static char *put_word(char *p, const char *w)
{
    while (*w)
        *p++ = *w++;
    return p;
}

/* One value at p (room for FC_FIELD_MAX bytes); returns the end. */
static char *put_value(char *p, double x)
{
    uint64_t bits, d;
    unsigned exp2;
    int neg, e, n;
    COPY(&bits, &x, sizeof bits);
    neg = (int)(bits >> 63);
    exp2 = (unsigned)((bits >> 52) & 0x7ff);
    if (exp2 == 0x7ff) {
        if (bits & 0xfffffffffffffULL)
            return put_word(p, "nan"); /* whatever its sign, as Python */
        return put_word(p, neg ? "-inf" : "inf");
    }
    if ((bits << 1) == 0)
        return put_word(p, neg ? "-0" : "0");
    if (exp2 != 0) { /* normal */
        double ax;
        uint64_t abits = bits & ~(1ULL << 63);
        COPY(&ax, &abits, sizeof ax);
        if (fast12(ax, abits, &d, &e))
            return put_digits(p, d, e, neg);
    }
    n = snprintf(p, FC_FIELD_MAX, "%.12g", x);
    return p + (n > 0 && n < FC_FIELD_MAX ? n : 0);
}

API long fc_rows_bound(long nrows, long ncols)
{
    if (nrows < 0)
        nrows = 0;
    if (ncols < 1)
        ncols = 1;
    return FC_FIELD_MAX * nrows * ncols;
}

API long fc_format_rows(const double *table, long nrows, long ncols, char *out, long cap)
{
    long r, c, bound = fc_rows_bound(nrows, ncols);
    char *p = out;
    if (cap < bound)
        return -bound;
    for (r = 0; r < nrows; r++) {
        const double *row = table + r * (ncols > 0 ? ncols : 0);
        for (c = 0; c < ncols; c++) {
            p = put_value(p, row[c]);
            *p++ = ',';
        }
        if (ncols > 0)
            p[-1] = '\n';
        else
            *p++ = '\n';
    }
    return (long)(p - out);
}

API int fc_path(double x)
{
    uint64_t bits, d;
    int e;
    COPY(&bits, &x, sizeof bits);
    bits &= ~(1ULL << 63);
    if (((bits >> 52) & 0x7ff) == 0x7ff || bits == 0)
        return 2;
    if (((bits >> 52) & 0x7ff) == 0)
        return 0;
    COPY(&x, &bits, sizeof x);
    return fast12(x, bits, &d, &e);
}

API int fc_digits(double x, int e_start, int64_t *digits, int *exponent)
{
    uint64_t d;
    if (!FC_FAST || !(x >= DBL_MIN && x <= DBL_MAX) || !search(x, e_start, &d, exponent))
        return 0;
    *digits = (int64_t)d;
    return 1;
}
