/* Slider: a mass with Coulomb and viscous friction driven by a saturated force; its relations over
   the velocity and the input are event-generating, as OpenModelica writes them. */
#ifndef Slider__MODEL_H
#define Slider__MODEL_H

#include <math.h>
#include "simulation_data.h"

#define Slider_NRELATIONS 4

void Slider_setupDataStruc(DATA *data, threadData_t *threadData);
int Slider_functionODE(DATA *data, threadData_t *threadData);
int Slider_function_ZeroCrossings(DATA *data, threadData_t *threadData, double *gout);

#endif
