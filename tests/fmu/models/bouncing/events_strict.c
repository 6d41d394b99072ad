/* Refusal case: the update tests h < 0, false on the crossing's surface h = 0 and true just past it. */
#include "model.h"

void getEventIndicators(ModelInstance *comp, double z[], size_t nz) {
    (void)nz;
    z[0] = M(h);
}

void eventUpdate(ModelInstance *comp) {
    if (M(h) < 0) {
        M(v) = -M(e) * M(v);
    }
}
