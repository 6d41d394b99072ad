/* Refusal case: a derivative that depends on a local variable never written. */
#include <math.h>
#include "model.h"

Status calculateValues(ModelInstance *comp) {
    double damping;
    if (M(n) > 5) damping = M(d);
    M(der_theta) = M(omega);
    M(der_omega) = -M(g) / M(L) * sin(M(theta)) - damping * M(omega);
    return OK;
}
