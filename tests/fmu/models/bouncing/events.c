/* The ball's event: z = h; at the floor moving down, v := -e v and the ball leaves just above it
   (a smaller bounce than v_min ends in rest: v and g become 0), as the Reference FMUs' BouncingBall. */
#include <float.h>
#include "model.h"

void getEventIndicators(ModelInstance *comp, double z[], size_t nz) {
    (void)nz;
    z[0] = M(h);
}

void eventUpdate(ModelInstance *comp) {
    if (M(h) <= 0 && M(v) < 0) {
        M(h) = DBL_MIN;
        M(v) = -M(v) * M(e);
        if (M(v) < M(v_min)) {
            M(v) = 0;
            M(g) = 0;
        }
        comp->valuesOfContinuousStatesChanged = true;
    } else {
        comp->valuesOfContinuousStatesChanged = false;
    }
    comp->nominalsOfContinuousStatesChanged = false;
    comp->terminateSimulation = false;
    comp->nextEventTimeDefined = false;
}
