/* A state-dependent branch without event indicators: the damping acts where theta <= 0 only (the hand-written Jacobian of fmi2Functions.c does not know it). */
#include <math.h>
#include "model.h"

Status calculateValues(ModelInstance *comp) {
    M(der_theta) = M(omega);
    if (M(theta) > 0) {
        M(der_omega) = -M(g) / M(L) * sin(M(theta));
    } else {
        M(der_omega) = -M(g) / M(L) * sin(M(theta)) - M(d) * M(omega);
    }
    return OK;
}
