/* The pendulum with Coulomb friction and a saturated torque, written as hand-written C writes them:
   a ternary for the friction's sign, fmin/fmax for the saturation, an if for the stiction band and
   fabs for the drag (no event indicators, like Modelica's noEvent/smooth). */
#include <math.h>
#include "model.h"

Status calculateValues(ModelInstance *comp) {
    const double J = M(m) * M(L) * M(L);
    const double torque = fmin(fmax(M(u), -0.5), 0.5);
    double friction;
    if (fabs(M(omega)) < 0.05 && fabs(torque) <= 0.2) {
        friction = 20 * M(omega);
    } else {
        friction = M(omega) > 0 ? 1 : -1;
    }
    M(der_theta) = M(omega);
    M(der_omega) = -(M(g) / M(L)) * sin(M(theta)) - M(d) * M(omega) * fabs(M(omega)) - 0.1 * friction + torque / J;
    M(energy) = 0.5 * J * M(omega) * M(omega) + M(m) * M(g) * M(L) * (1 - cos(M(theta)));
    return OK;
}
