/* Refusal case: an event iteration that never ends (it asks for new discrete states while h <= 0). */
#include "model.h"

void getEventIndicators(ModelInstance *comp, double z[], size_t nz) {
    (void)nz;
    z[0] = M(h);
}

void eventUpdate(ModelInstance *comp) {
    if (M(h) <= 0) {
        M(v) = -M(e) * M(v);
        comp->newDiscreteStatesNeeded = true;
    }
}
