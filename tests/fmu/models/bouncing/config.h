/* A bouncing ball with a state event and a reset, written in the Reference FMUs layout. */
#ifndef config_h
#define config_h

#define MODEL_IDENTIFIER BouncingBall
#define INSTANTIATION_TOKEN "{1c2f4a4e-8d4b-4f0e-9b1c-5e0b6d9a7c31}"

#define NX 2
#define NZ 1

typedef enum { vr_time, vr_h, vr_der_h, vr_v, vr_der_v, vr_g, vr_e, vr_v_min, vr_ground } ValueReference;

typedef struct {
    double h;
    double v;
    double g;
    double e;
    double v_min;
    double ground; /* an input of the events_ground.c variant only */
} ModelData;

#endif /* config_h */
