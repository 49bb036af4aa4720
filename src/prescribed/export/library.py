"""The C that translated Python calls become: math functions, small helpers, reserved names."""

from __future__ import annotations

import builtins
import math

import numpy as np

#: Python functions of one or two reals and the C ``<math.h>`` function they become
#: (through a macro that picks the float variant in a float build).
MATH = {
    np.sin: "sin",
    np.cos: "cos",
    np.tan: "tan",
    np.exp: "exp",
    np.log: "log",
    np.sqrt: "sqrt",
    np.abs: "fabs",
    np.absolute: "fabs",
    np.tanh: "tanh",
    np.arctan: "atan",
    np.arcsin: "asin",
    np.arccos: "acos",
    np.arctan2: "atan2",
    np.sinh: "sinh",
    np.cosh: "cosh",
    np.log10: "log10",
    np.floor: "floor",
    np.ceil: "ceil",
    np.power: "pow",
    np.fmod: "fmod",
    math.sin: "sin",
    math.cos: "cos",
    math.tan: "tan",
    math.exp: "exp",
    math.log: "log",
    math.sqrt: "sqrt",
    math.fabs: "fabs",
    math.tanh: "tanh",
    math.atan: "atan",
    math.asin: "asin",
    math.acos: "acos",
    math.atan2: "atan2",
    math.sinh: "sinh",
    math.cosh: "cosh",
    math.log10: "log10",
    math.pow: "pow",
}

#: Functions written as helpers in the generated file (name → C definition without its
#: storage class, which the program's profile gives), emitted when used.
HELPERS = {
    "sign": """prescribed_real pr_sign(prescribed_real x)
{
    /* numpy.sign: -1, 0 or 1, NaN for NaN */
    return x > PR_C(0.0) ? PR_C(1.0) : (x < PR_C(0.0) ? PR_C(-1.0) : x);
}""",
    "powi": """prescribed_real pr_powi(prescribed_real x, long n)
{
    /* x ** n for an integer n, by repeated squaring (as the simulator computes it) */
    prescribed_real r = PR_C(1.0);
    long e = n < 0 ? -n : n;
    for (;;) {
        if (e & 1) {
            r *= x;
        }
        e >>= 1;
        if (e == 0) {
            break;
        }
        x *= x;
    }
    return n < 0 ? PR_C(1.0) / r : r;
}""",
    "slice_length": """long pr_slice_length(long start, long stop, long n)
{
    /* len(a[start:stop]) of an array of n, start >= 0 (Python's clamping) */
    stop = stop < 0 ? stop + n : stop;
    stop = stop < 0 ? 0 : (stop > n ? n : stop);
    start = start > n ? n : start;
    return stop > start ? stop - start : 0;
}""",
    "ipow": """long pr_ipow(long x, long n)
{
    /* x ** n for integers, n >= 0 (an integer, as in Python) */
    long r = 1;
    for (;;) {
        if (n & 1) {
            r *= x;
        }
        n >>= 1;
        if (n == 0) {
            break;
        }
        x *= x;
    }
    return r;
}""",
    "iabs": """long pr_iabs(long x)
{
    return x < 0 ? -x : x;
}""",
    "minimum": """prescribed_real pr_minimum(prescribed_real a, prescribed_real b)
{
    /* numpy.minimum: NaN if either is NaN */
    return a != a ? a : (b != b ? b : (b < a ? b : a));
}""",
    "maximum": """prescribed_real pr_maximum(prescribed_real a, prescribed_real b)
{
    /* numpy.maximum: NaN if either is NaN */
    return a != a ? a : (b != b ? b : (b > a ? b : a));
}""",
}

_MATH_NAMES = """
acos asin atan atan2 ceil cos cosh exp fabs floor fmod frexp ldexp log log10 modf pow sin sinh
sqrt tan tanh acosh asinh atanh cbrt copysign erf erfc exp2 expm1 fdim fma fmax fmin hypot ilogb
lgamma llrint llround log1p log2 logb lrint lround nan nearbyint nextafter nexttoward remainder
remquo rint round scalbln scalbn tgamma trunc gamma y0 y1 yn j0 j1 jn
""".split()

#: Names a translated Python name must not take in C: C99's keywords (and GNU C's), the
#: functions and macros of <math.h> (each with its float and long double variant) and of
#: <stdio.h> (which the example program includes before the header), and the generated
#: code's own types. A name here gets a ``_`` appended.
RESERVED = frozenset(
    """
auto break case char const continue default do double else enum extern float for goto if
inline int long register restrict return short signed sizeof static struct switch typedef union
unsigned void volatile while _Bool _Complex _Imaginary _Alignas _Alignof _Atomic _Generic
_Noreturn _Static_assert _Thread_local asm typeof bool true false main
isfinite isnan isinf signbit fpclassify isnormal isgreater isgreaterequal isless islessequal
islessgreater isunordered INFINITY NAN HUGE_VAL HUGE_VALF HUGE_VALL FP_NAN FP_INFINITE FP_ZERO
FP_NORMAL FP_SUBNORMAL FP_FAST_FMA FP_FAST_FMAF FP_FAST_FMAL FP_ILOGB0 FP_ILOGBNAN MATH_ERRNO
MATH_ERREXCEPT math_errhandling float_t double_t M_E M_LOG2E M_LOG10E M_LN2 M_LN10 M_PI
M_PI_2 M_PI_4 M_1_PI M_2_PI M_2_SQRTPI M_SQRT2 M_SQRT1_2 EDOM ERANGE EILSEQ errno
EOF NULL BUFSIZ FILENAME_MAX FOPEN_MAX L_tmpnam SEEK_CUR SEEK_END SEEK_SET TMP_MAX _IOFBF
_IOLBF _IONBF FILE fpos_t size_t stdin stdout stderr printf fprintf sprintf snprintf scanf
fscanf sscanf getc putc getchar putchar fgetc fputc fgets fputs puts fopen fclose fflush
fread fwrite remove rename feof ferror perror offsetof ptrdiff_t wchar_t
prescribed_real PRESCRIBED_REAL PRESCRIBED_REAL_DEFINED
""".split()
    + _MATH_NAMES
    + [f"{name}f" for name in _MATH_NAMES]
    + [f"{name}l" for name in _MATH_NAMES]
)


def reserved(name: str) -> bool:
    """Whether C name ``name`` is taken: :data:`RESERVED`, or reserved to the implementation
    (a leading underscore and a capital, or two underscores)."""
    return (
        name in RESERVED
        or name.startswith("__")
        or (len(name) > 1 and name[0] == "_" and name[1].isupper())
    )


PYTHON_BUILTINS = vars(builtins)
