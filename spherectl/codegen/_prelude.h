/* spherectl C prelude: scalar type, maths-library names, array views (written once, used by every source). */
#include <math.h>
#include <stdint.h>
#include <string.h>

#ifdef SC_FLOAT
typedef float sc_real;
#define SC_SQRT sqrtf
#define SC_FABS fabsf
#define SC_SIN sinf
#define SC_COS cosf
#define SC_TANH tanhf
#define SC_EXP expf
#define SC_LOG logf
#define SC_ATAN2 atan2f
#define SC_ASIN asinf
#define SC_FLOOR floorf
#define SC_POW powf
#else
typedef double sc_real;
#define SC_SQRT sqrt
#define SC_FABS fabs
#define SC_SIN sin
#define SC_COS cos
#define SC_TANH tanh
#define SC_EXP exp
#define SC_LOG log
#define SC_ATAN2 atan2
#define SC_ASIN asin
#define SC_FLOOR floor
#define SC_POW pow
#endif
#define R(v) ((sc_real)(v))
/* every function is static inline: a source may hold functions a given export does not call */
#define SC_FN static inline
#define SC_PI R(3.141592653589793)

/* Array views: data and shape (n1 = 1 for 1-D arrays); element [i, j] is d[i * n1 + j]. */
typedef struct { const sc_real *d; int64_t n0, n1; } sc_arr;
typedef struct { sc_real *d; int64_t n0, n1; } sc_buf;
typedef struct { const int64_t *d; int64_t n0, n1; } sc_iarr;
typedef struct { int64_t *d; int64_t n0, n1; } sc_ibuf;
typedef struct { const uint64_t *d; int64_t n0, n1; } sc_uarr;
typedef struct { const unsigned char *d; int64_t n0, n1; } sc_barr;

/* Python's (and numba's) min/max of two numbers: min(a, b) is b only if b < a (NaN handling included). */
SC_FN sc_real sc_min(sc_real a, sc_real b) { return b < a ? b : a; }
SC_FN sc_real sc_max(sc_real a, sc_real b) { return b > a ? b : a; }
/* NumPy's sign: 0 at 0, NaN for NaN. */
SC_FN sc_real sc_sign(sc_real s) { return s > R(0.0) ? R(1.0) : (s < R(0.0) ? R(-1.0) : s * R(0.0)); }
/* NumPy's minimum/maximum/clip: NaN propagates. */
SC_FN sc_real sc_npmin(sc_real a, sc_real b) { return (a != a || b != b) ? a + b : (a < b ? a : b); }
SC_FN sc_real sc_npmax(sc_real a, sc_real b) { return (a != a || b != b) ? a + b : (a > b ? a : b); }
