/* Refusal case: an implicit equation solved by Newton iteration (a nonlinear algebraic loop). */
#include <math.h>
#include "model.h"

Status calculateValues(ModelInstance *comp) {
    double z = M(omega);
    for (int k = 0; k < 50; k++) {
        const double r = z * z * z + z - M(u);
        if (r * r < 1e-24) break;
        z -= r / (3 * z * z + 1);
    }
    M(der_theta) = M(omega);
    M(der_omega) = -M(g) / M(L) * sin(M(theta)) + z;
    return OK;
}
