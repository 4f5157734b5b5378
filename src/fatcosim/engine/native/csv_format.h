/* The result.csv number formatter: rows of doubles as text, byte-identical to
 * numpy.savetxt(fmt="%.17g", delimiter=","), i.e. Python's '%.17g' % v (lossless: every
 * double reads back exactly). See csv_format.c. */
#ifndef FC_CSV_FORMAT_H
#define FC_CSV_FORMAT_H

#include <stdint.h>

/* Bytes one field may take, its delimiter (',' or '\n') included:
 * "-1.2345678901234567e-308," is 25. A row of ncols fields takes at most FC_FIELD_MAX * ncols bytes (one if ncols is 0). */
#define FC_FIELD_MAX 32

/* Bytes fc_format_rows may need for nrows x ncols values (negative counts as 0). */
long fc_rows_bound(long nrows, long ncols);

/* Format nrows x ncols doubles (row-major, contiguous) into out: each row's values in
 * '%.17g' joined by ',' and ended by '\n', no terminating NUL. Returns the bytes written;
 * when cap < fc_rows_bound(nrows, ncols), writes nothing and returns minus that bound. */
long fc_format_rows(const double *table, long nrows, long ncols, char *out, long cap);

/* Which way a value is written: 1 by the digit generator, 0 by the snprintf fallback, 2 for
 * nan, inf and zeros (no digits). For the tests, to show both ways were exercised. */
int fc_path(double x);

/* The digit generator alone, its search started at decimal exponent e_start (for the tests:
 * the estimate is nearly always right, so the search's other branches need a push): for a
 * positive normal x, 1 with the 17 digits (10^16 <= digits < 10^17) and the exponent of
 * x's %.17g, or 0 where the value would go to snprintf. */
int fc_digits(double x, int e_start, int64_t *digits, int *exponent);

#endif
