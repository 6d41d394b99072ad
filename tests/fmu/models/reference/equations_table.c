/* Refusal case: a derivative read from an interpolation table of an external library. */
#include <math.h>
#include "model.h"

double ModelicaStandardTables_CombiTable1D_getValue(void *table, int column, double u);

Status calculateValues(ModelInstance *comp) {
    M(der_theta) = M(omega);
    M(der_omega) = ModelicaStandardTables_CombiTable1D_getValue(0, 1, M(theta));
    return OK;
}
