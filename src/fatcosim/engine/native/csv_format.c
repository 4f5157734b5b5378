/* result.csv's numbers, fast and lossless: '%.17g' of each double, byte-identical to
 * Python's '%.17g' % v, at a fraction of snprintf's cost. 17 significant digits name every
 * double exactly: float(text) gives the value back, bit for bit.
 *
 * Python and glibc both print the correctly rounded decimal (round half to even on an exact
 * tie); they differ only for a NaN with the sign bit set, which glibc prints "-nan" and
 * Python "nan". So the output is specified by the exact value of the double, and this file
 * produces it in two ways:
 *
 * - the digit generator (fast17): 17 significant digits from an exact product by a power of
 *   ten (Dekker's two-product), rounded exactly, written in %g's layout by hand;
 * - snprintf("%.17g") for every value the generator does not cover (decimal exponents
 *   outside [-28, 16], subnormals, a near tie after two roundings, a compiler without strict
 *   double evaluation). On result.csv's values these are rare (see fc_path and
 *   tests/test_csv_format.py), so their ~0.3 us do not matter.
 *
 * No state: the lookup tables are read-only. */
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
 * round() is to the nearest integer, ties to even. Let X > 0 be a normal double. Its %.17g
 * digits are D = round(X * 10^(16 - E)) with E the decimal exponent floor(log10 X), so that
 * 10^16 <= D <= 10^17; D = 10^17 (X rounds up to the next power of ten) is written as 10^16
 * with exponent E + 1. Define F(e) = round(X * 10^(16 - e)), non-increasing in e. Then the
 * answer is (F(e), e) for the smallest e with F(e) < 10^17:
 *   - for e <= E - 1, X * 10^(16 - e) >= 10 * 10^16, so F(e) >= 10^17;
 *   - if F(E) < 10^17 the answer is (F(E), E);
 *   - else X * 10^(16 - E) >= 10^17 - 1/2, so X * 10^(15 - E) >= 10^16 - 1/20 (and < 10^16),
 *     F(E + 1) = 10^16, and (10^16, E + 1) is the answer.
 * The search starts at an estimate of E and moves by one:
 *   - F(e) >= 10^17: e is too small, e + 1;
 *   - F(e) < 10^16: then X * 10^(16 - e) < 10^16 - 1/2, so F(e - 1) < 10^17 - 5: e - 1;
 *   - 10^16 < F(e) < 10^17: then X * 10^(17 - e) >= 10^17 + 5, F(e - 1) >= 10^17: done;
 *   - F(e) = 10^16: F(e - 1) decides: if it is < 10^17, (F(e - 1), e - 1) is the answer,
 *     else (10^16, e). Known to be >= 10^17 if we came up.
 * The moves never reverse: after F(e) >= 10^17, X * 10^(15 - e) >= 10^16 - 1/20, so
 * F(e + 1) >= 10^16; after F(e) < 10^16, F(e - 1) < 10^17 (above). The code returns 0
 * (snprintf) if they did, or after four steps: the estimate is within one of the answer,
 * and a start two off either way still ends in four (tests/test_csv_format.py tries both).
 *
 * Computing F(e). Let k = 16 - e and Y = X * 10^k (exact, real); the search only needs
 * F(e) exactly when 10^16 <= F(e) <= 10^17, and otherwise which side it is on. The powers
 * 10^0 .. 10^22 are exact doubles (5^22 < 2^53). Dekker's two-product gives, for doubles a, b,
 * hi = fl(a b) and lo with hi + lo = a b exactly (no overflow or underflow here: the factors
 * are within 10^-28 .. 10^23, the products below 2^62).
 *   - 0 <= k <= 22: (hi, lo) = two_product(X, 10^k), Y = hi + lo exactly. If hi < 2^53,
 *     Y < 2^53 + 1 < 10^16: F(e) < 10^16. Else hi is an even integer (its ulp is >= 2) and
 *     |lo| <= ulp(hi) / 2, so round(Y) = hi + rint(lo), rint to nearest even: on an exact tie
 *     lo = m + 1/2 and the even one of hi + m, hi + m + 1 is hi + rint(lo). Exact, always.
 *   - 22 < k <= 44: (h1, l1) = two_product(X, 10^22), then (hi, lo) = two_product(h1, p) with
 *     p = 10^(k - 22), t = fl(l1 p) and s = fl(lo + t): Y = hi + lo + l1 p exactly. With
 *     hi < 2^62, |l1 p| <= 2^-53 Y (1 + 2^-52) <= 2^9 + 1 and |lo| <= 2^9, so t errs by at most
 *     2^-44 and s (|s| < 2^11) by at most 2^-42: |Y - (hi + s)| < 2^-41. If hi < 2^53,
 *     Y < 2^53 + 2^10 < 10^16. Else let m = rint(s) and g = s - m (exact); if |g| <= 1/2 -
 *     2^-40 no half-integer lies between hi + s and Y, and round(Y) = hi + m. Otherwise (a
 *     near tie) the value goes to snprintf.
 *   - k < 0 (X >= 10^17) or k > 44 (X < 10^-28): snprintf.
 * In both cases hi >= 2^62 means Y > 10^17 for certain.
 * The estimate of E only has to be near: floor(log10 2^e2) from the binary exponent e2,
 * plus one if X >= 10^(that + 1) (a table of rounded powers); the search corrects it. */

#define TIE_MARGIN (1.0 / 1099511627776.0) /* 2^-40, the bound above */
#define P17 100000000000000000ULL          /* 10^17 */
#define P16 10000000000000000ULL           /* 10^16 */
#define TWO53 9007199254740992.0           /* 2^53 */
#define TWO62 4611686018427387904.0        /* 2^62 */
#define ROUNDER 6755399441055744.0         /* 1.5 * 2^52: (s + R) - R = rint(s) for |s| < 2^51 */

/* a = ah + al with ah, al of at most 26 significant bits each (Veltkamp), exact. */
static void split(double a, double *ah, double *al)
{
    double c = 134217729.0 * a; /* 2^27 + 1 */
    *ah = c - (c - a);
    *al = a - *ah;
}

/* hi = fl(a b), lo = a b - hi exactly (Dekker): needs every operation rounded once to double. */
static void two_product(double a, double b, double *hi, double *lo)
{
    double ah, al, bh, bl;
    *hi = a * b;
    split(a, &ah, &al);
    split(b, &bh, &bl);
    *lo = ((ah * bh - *hi) + ah * bl + al * bh) + al * bl;
}

/* F(e) into *d, exact when 10^16 <= F(e) <= 10^17; 0 when it is < 10^16 for certain, 10^17
 * when it is > 10^17 for certain. Returns 0 where the proof does not cover it. */
static int digits_at(double x, int e, uint64_t *d)
{
    static const double p10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                   1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                   1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
    int k = 16 - e;
    double hi, lo, s, m;
    if (k < 0 || k > 44)
        return 0;
    if (k <= 22) {
        two_product(x, p10[k], &hi, &lo);
        s = lo;
    } else {
        double h1, l1;
        two_product(x, p10[22], &h1, &l1);
        two_product(h1, p10[k - 22], &hi, &lo);
        s = lo + l1 * p10[k - 22];
    }
    if (hi < TWO53) {
        *d = 0;
        return 1;
    }
    if (hi >= TWO62) {
        *d = P17;
        return 1;
    }
    m = (s + ROUNDER) - ROUNDER;
    if (k > 22) {
        double g = s - m;
        /* & not &&: one predictable branch */
        if ((g > 0.5 - TIE_MARGIN) | (g < -0.5 + TIE_MARGIN))
            return 0;
    }
    *d = (uint64_t)hi + (uint64_t)(int64_t)m; /* hi < 2^62 is an integer; m may be negative */
    return 1;
}

/* The search above from e: the 17 digits D (10^16 <= D < 10^17) and decimal exponent of
 * x > 0 (normal); 0 if the proof does not cover x or the start was too far off (more than
 * two from the answer). */
static int search(double x, int e, uint64_t *digits, int *exponent)
{
    int step, came_up = 0, came_down = 0;
    uint64_t d, d2;
    for (step = 0; step < 4; step++) {
        if (!digits_at(x, e, &d))
            return 0;
        if (d >= P17) {
            if (came_down)
                return 0; /* cannot happen (see above); keeps the loop honest */
            e++;
            came_up = 1;
            continue;
        }
        if (d < P16) {
            if (came_up)
                return 0; /* cannot happen either */
            e--;
            came_down = 1;
            continue;
        }
        if (d == P16 && !came_up) {
            if (!digits_at(x, e - 1, &d2))
                return 0;
            if (d2 < P17) {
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
static int fast17(double x, uint64_t bits, uint64_t *digits, int *exponent)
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
 * %g with precision P = 17 and decimal exponent E of the rounded value: fixed notation when
 * -4 <= E < 17, else d.ddde+XX (at least two exponent digits); trailing zeros of the
 * fraction and a bare '.' are dropped. */

/* The digits as bytes, without a division nor a table: the "SWAR" way (several small
 * numbers in the lanes of one 64-bit integer, all split at once). A lane holding v < 10^4
 * is split into v / 100 and v % 100 by (v * 10486) >> 20, exact for v < 43,699; a lane
 * holding v < 100 into v / 10 and v % 10 by (v * 103) >> 10, exact for v < 179. No lane's
 * product reaches the next lane (10^4 * 10486 < 2^27 in 32-bit lanes, 100 * 103 < 2^14 in
 * 16-bit ones), and the masks drop the bits that the next lane's product shifts into a lane.
 * The result holds one digit (0..9) per byte, the first digit in the lowest byte: in memory
 * order on a little-endian machine (and byte-swapped on a big-endian one, below). */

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

/* n <= 17 bytes from src to p; returns p + n. */
static char *put_n(char *p, const char *src, int n)
{
    while (n-- > 0)
        *p++ = *src++;
    return p;
}

/* The value -1^neg * d * 10^(e - 16) at p, in %.17g's layout; returns the end. */
static char *put_digits(char *p, uint64_t d, int e, int neg)
{
    char dig[24]; /* the 17 digits as text, then room for the 8-byte stores */
    uint32_t first = (uint32_t)(d / P16);          /* 1..9 */
    uint64_t rest = d - (uint64_t)first * P16;     /* < 10^16 */
    uint32_t mid = (uint32_t)(rest / 100000000u);  /* digits 2-9 */
    uint32_t low = (uint32_t)(rest - (uint64_t)mid * 100000000u); /* digits 10-17 */
    uint64_t wm = digits8(mid), wl = digits8(low);
    /* the significant digits: up to the last nonzero one (the first digit is nonzero) */
    int nd = wl ? 9 + byte_len(wl) : (wm ? 1 + byte_len(wm) : 1);
    dig[0] = (char)('0' + first);
    store8(dig + 1, wm | ASCII0);
    store8(dig + 9, wl | ASCII0);
    *p = '-';
    p += neg;
    if (e >= 0 && e < 17) { /* ddd.ddd: e + 1 integer digits */
        int s = e + 1;
        p = put_n(p, dig, s);
        if (nd <= s)
            return p;
        *p++ = '.';
        return put_n(p, dig + s, nd - s);
    }
    if (e < 0 && e >= -4) { /* 0.000ddd: -e - 1 zeros after the point */
        COPY(p, "0.000000", 8);
        return put_n(p + 1 - e, dig, nd);
    }
    *p++ = dig[0]; /* d.ddde+XX */
    if (nd > 1) {
        *p++ = '.';
        p = put_n(p, dig + 1, nd - 1);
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
        if (fast17(ax, abits, &d, &e))
            return put_digits(p, d, e, neg);
    }
    n = snprintf(p, FC_FIELD_MAX, "%.17g", x);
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
    return fast17(x, bits, &d, &e);
}

API int fc_digits(double x, int e_start, int64_t *digits, int *exponent)
{
    uint64_t d;
    if (!FC_FAST || !(x >= DBL_MIN && x <= DBL_MAX) || !search(x, e_start, &d, exponent))
        return 0;
    *digits = (int64_t)d;
    return 1;
}
