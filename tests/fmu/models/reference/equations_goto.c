/* Refusal case: control flow the interpreter does not support (a goto into a nested block). */
#include <math.h>
#include "model.h"

Status calculateValues(ModelInstance *comp) {
    M(der_theta) = M(omega);
    if (M(n) > 1) goto damped;
    M(der_omega) = -M(g) / M(L) * sin(M(theta));
    return OK;
    {
damped:
        M(der_omega) = -M(g) / M(L) * sin(M(theta)) - M(d) * M(omega);
    }
    return OK;
}
