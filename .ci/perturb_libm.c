/* Preloaded by .ci/libm-independence: each libm function below (the transcendental
   ones Rust's std and glam call) returns its result one ulp up. vislab takes its
   transcendental functions from the `libm` crate, so its golden figures must not move
   under this; with the system's libm they did (76 figures). Built with -fno-builtin, or
   the compiler turns sincosf's two calls back into a call to sincosf. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <math.h>

static float up_f(float r) { return nextafterf(r, INFINITY); }
static double up_d(double r) { return nextafter(r, INFINITY); }

#define ONE(name, T, UP) \
    T name(T x) { static T (*f)(T); if (!f) f = dlsym(RTLD_NEXT, #name); return UP(f(x)); }
#define TWO(name, T, UP) \
    T name(T y, T x) { static T (*f)(T, T); if (!f) f = dlsym(RTLD_NEXT, #name); return UP(f(y, x)); }

ONE(sinf, float, up_f) ONE(cosf, float, up_f) ONE(tanf, float, up_f) ONE(asinf, float, up_f)
ONE(acosf, float, up_f) ONE(atanf, float, up_f) ONE(expf, float, up_f) ONE(exp2f, float, up_f)
ONE(logf, float, up_f) ONE(log2f, float, up_f) ONE(log10f, float, up_f) ONE(cbrtf, float, up_f)
ONE(sin, double, up_d) ONE(cos, double, up_d) ONE(tan, double, up_d) ONE(asin, double, up_d)
ONE(acos, double, up_d) ONE(atan, double, up_d) ONE(exp, double, up_d) ONE(exp2, double, up_d)
ONE(log, double, up_d) ONE(log2, double, up_d) ONE(log10, double, up_d) ONE(cbrt, double, up_d)
TWO(atan2f, float, up_f) TWO(powf, float, up_f) TWO(hypotf, float, up_f)
TWO(atan2, double, up_d) TWO(pow, double, up_d) TWO(hypot, double, up_d)

void sincosf(float x, float *s, float *c) { *s = sinf(x); *c = cosf(x); }
void sincos(double x, double *s, double *c) { *s = sin(x); *c = cos(x); }
