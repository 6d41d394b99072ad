/* Refusal case: a state-dependent branch (a when-clause / state event without event indicators). */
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
