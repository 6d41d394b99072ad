/* Refusal case: a derivative computed by a function whose source is not in the FMU. */
#include <math.h>
#include "model.h"

double friction(double omega);

Status calculateValues(ModelInstance *comp) {
    M(der_theta) = M(omega);
    M(der_omega) = -M(g) / M(L) * sin(M(theta)) - friction(M(omega));
    return OK;
}
