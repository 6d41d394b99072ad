#ifndef FMIREACH_MATH_H
#define FMIREACH_MATH_H
double sqrt(double); double exp(double); double log(double); double log10(double);
double sin(double); double cos(double); double tan(double);
double asin(double); double acos(double); double atan(double); double atan2(double, double);
double sinh(double); double cosh(double); double tanh(double);
double pow(double, double); double fabs(double); double floor(double); double ceil(double);
double fmod(double, double); double fmax(double, double); double fmin(double, double);
double round(double); double trunc(double); double copysign(double, double); double hypot(double, double);
double cbrt(double); double expm1(double); double log1p(double); double log2(double); double exp2(double);
float sqrtf(float); float expf(float); float logf(float); float sinf(float); float cosf(float);
float tanf(float); float atanf(float); float tanhf(float); float powf(float, float); float fabsf(float);
int isnan(double); int isinf(double); int isfinite(double); int signbit(double);
#define HUGE_VAL (1.0 / 0.0)
#define INFINITY (1.0 / 0.0)
#define NAN (0.0 / 0.0)
#define M_PI 3.14159265358979323846
#define M_E 2.7182818284590452354
#define M_PI_2 1.57079632679489661923
#define M_PI_4 0.78539816339744830962
#define M_LN2 0.69314718055994530942
#define M_LN10 2.30258509299404568402
#define M_SQRT2 1.41421356237309504880
#endif
