/* Optional compiled tokenizer for BVH MOTION rows (motionlab.io.bvh loads it with ctypes).
 *
 * emsf_parse_rows reads whitespace-separated decimal numbers, `ncols` per non-empty line, into
 * `out` (row-major). Each token must match the BVH number grammar of motionlab.io.bvh
 * ([-+]?(digits[.digits] | .digits)([eE][-+]?digits)?). Tokens of at most 15 significant digits
 * whose decimal exponent is within 10^+-22 (every value BVH exporters write) are converted by
 * Clinger's fast path: the digits as an exact integer m < 2^53, times or divided by an exact
 * power of ten, one IEEE-rounded operation, hence the correctly rounded double. Other tokens go
 * to strtod_l in the "C" locale, which glibc rounds correctly. Either way values equal Python's
 * float() bit for bit (the tests compare them).
 *
 * Returns the number of rows parsed, or -1 on the first problem (a bad token, a row of the
 * wrong length, more rows than `max_rows`); the caller then runs the Python parser, whose job
 * is to name the exact problem. ctypes releases the GIL during the call, so chunks of one file
 * can be parsed on several threads.
 *
 * Build: make setup compiles it when a C compiler is present (cc -O2 -shared -fPIC); without
 * one the reader falls back to numpy/pandas, slower but identical in results.
 */
#define _GNU_SOURCE
#include <locale.h>
#include <stdlib.h>

static locale_t c_locale(void) {
    static locale_t loc = (locale_t)0;
    if (loc == (locale_t)0) {
        loc = newlocale(LC_NUMERIC_MASK, "C", (locale_t)0);
    }
    return loc;
}

static int is_space(char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
}

static int is_digit(char c) { return c >= '0' && c <= '9'; }

static const double POW10[23] = {
    1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
    1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
};

/* Parse the number token at p. Returns its length (0 if p does not start a token of the
 * grammar that ends at a separator) and stores the value in *value. */
static long parse_number(const char *p, const char *end, locale_t loc, double *value) {
    const char *q = p;
    int negative = 0;
    unsigned long long m = 0;
    long digits = 0, significant = 0, int_digits = 0, frac_digits = 0, exp10 = 0;
    if (q < end && (*q == '+' || *q == '-')) negative = (*q++ == '-');
    while (q < end && is_digit(*q)) {
        if (significant || *q != '0') {
            if (significant < 19) m = m * 10 + (unsigned long long)(*q - '0');
            else exp10++; /* digits beyond what we keep: the slow path below takes over */
            significant++;
        }
        q++;
        int_digits++;
    }
    if (q < end && *q == '.') {
        q++;
        while (q < end && is_digit(*q)) {
            if (significant || *q != '0') {
                if (significant < 19) {
                    m = m * 10 + (unsigned long long)(*q - '0');
                    exp10--;
                }
                significant++;
            } else {
                exp10--;
            }
            q++;
            frac_digits++;
        }
    }
    digits = int_digits + frac_digits;
    if (digits == 0) return 0;
    if (q < end && (*q == 'e' || *q == 'E')) {
        const char *r = q + 1;
        int exp_negative = 0;
        long e = 0, exp_digits = 0;
        if (r < end && (*r == '+' || *r == '-')) exp_negative = (*r++ == '-');
        while (r < end && is_digit(*r)) {
            if (e < 100000) e = e * 10 + (*r - '0');
            r++;
            exp_digits++;
        }
        if (exp_digits == 0) return 0;
        exp10 += exp_negative ? -e : e;
        q = r;
    }
    if (q < end && !is_space(*q) && *q != '\n') return 0;
    long n = (long)(q - p);
    if (significant <= 15 && exp10 >= -22 && exp10 <= 22) {
        double v = (double)m; /* exact: m < 10^15 < 2^53 */
        v = exp10 < 0 ? v / POW10[-exp10] : v * POW10[exp10];
        *value = negative ? -v : v;
        return n;
    }
    char token[128];
    if (n >= (long)sizeof(token)) return 0;
    /* strtod needs a terminated string; the buffer is not, so copy the token. */
    for (long i = 0; i < n; i++) token[i] = p[i];
    token[n] = '\0';
    char *stop = NULL;
    *value = strtod_l(token, &stop, loc);
    return stop == token + n ? n : 0;
}

long emsf_parse_rows(const char *buf, long len, long ncols, double *out, long max_rows) {
    locale_t loc = c_locale();
    if (loc == (locale_t)0 || ncols <= 0) return -1;
    const char *p = buf, *end = buf + len;
    long rows = 0, col = 0;
    while (p < end) {
        char c = *p;
        if (c == '\n') {
            if (col != 0) {
                if (col != ncols) return -1;
                rows++;
                col = 0;
            }
            p++;
            continue;
        }
        if (is_space(c)) { p++; continue; }
        if (col == ncols || rows >= max_rows) return -1;
        double v;
        long n = parse_number(p, end, loc, &v);
        if (n == 0) return -1;
        if (!(v - v == 0.0)) return -1; /* inf or nan (from overflow) */
        out[rows * ncols + col] = v;
        col++;
        p += n;
    }
    if (col != 0) {
        if (col != ncols) return -1;
        rows++;
    }
    return rows;
}
