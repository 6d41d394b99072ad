/* TwoMass: two rigidly coupled masses on a cubic spring; the coupling force is a torn linear loop. */
#ifndef TwoMass__MODEL_H
#define TwoMass__MODEL_H

#include <math.h>
#include "simulation_data.h"

void TwoMass_setupDataStruc(DATA *data, threadData_t *threadData);
void TwoMass_initialLinearSystem(int nLinearSystems, LINEAR_SYSTEM_DATA *linearSystemData);
int TwoMass_updateBoundParameters(DATA *data, threadData_t *threadData);
int TwoMass_functionODE(DATA *data, threadData_t *threadData);
int TwoMass_functionLocalKnownVars(DATA *data, threadData_t *threadData);

#endif
