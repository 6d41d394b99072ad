/* A damped pendulum with a torque input, written in the Reference FMUs layout. */
#ifndef config_h
#define config_h

#include <stdint.h>

#define MODEL_IDENTIFIER Pendulum
#define INSTANTIATION_TOKEN "{6d2f0a60-5c1e-4d4b-9a43-7c1f3b0b2a11}"

#define HAS_CONTINUOUS_STATES
#define NX 2
#define NZ 0
#define N_LINKS 3

typedef enum {
    vr_time, vr_theta, vr_der_theta, vr_omega, vr_der_omega, vr_u, vr_g, vr_L, vr_m, vr_d, vr_energy, vr_n
} ValueReference;

typedef struct {
    double theta;
    double der_theta;
    double omega;
    double der_omega;
    double u;
    double g;
    double L;
    double m;
    double d;
    double energy;
    int32_t n;
    double link[N_LINKS];
} ModelData;

#endif /* config_h */
