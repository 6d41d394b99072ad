/* The ball over a ground whose height is an input: z = h - ground, and the ball leaves it at its height. */
#include "model.h"

void getEventIndicators(ModelInstance *comp, double z[], size_t nz) {
    (void)nz;
    z[0] = M(h) - M(ground);
}

void eventUpdate(ModelInstance *comp) {
    if (M(h) <= M(ground) && M(v) < 0) {
        M(h) = M(ground);
        M(v) = -M(e) * M(v);
    }
}
