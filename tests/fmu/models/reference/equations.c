/* The pendulum's equations: calculateValues of the Reference FMUs layout. */
#include <math.h>
#include "model.h"

static double inertia(ModelInstance *comp) {
    double total = 0;
    for (int i = 0; i < M(n); i++) {
        total += M(link)[i];
    }
    return M(m) * M(L) * M(L) * total;
}

Status calculateValues(ModelInstance *comp) {
    if (M(L) <= 0) {
        logError(comp, "L must be positive");
        return Error;
    }
    const double J = inertia(comp);
    M(der_theta) = M(omega);
    M(der_omega) = -(M(g) / M(L)) * sin(M(theta)) - M(d) * M(omega) + M(u) / J;
    M(energy) = 0.5 * J * pow(M(omega), 2) + M(m) * M(g) * M(L) * (1 - cos(M(theta)));
    return OK;
}
