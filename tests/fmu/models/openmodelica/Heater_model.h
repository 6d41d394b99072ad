/* Heater: a thermal mass whose heating power and heat loss are 1-D tables with literal data
   (Modelica.Blocks.Tables.CombiTable1Ds, as OpenModelica generates them). */
#ifndef Heater__MODEL_H
#define Heater__MODEL_H

#include <math.h>
#include "simulation_data.h"

void Heater_setupDataStruc(DATA *data, threadData_t *threadData);
int Heater_updateBoundParameters(DATA *data, threadData_t *threadData);
int Heater_functionODE(DATA *data, threadData_t *threadData);
modelica_complex omc_Modelica_Blocks_Types_ExternalCombiTable1D_constructor(threadData_t *threadData,
    modelica_string _tableName, modelica_string _fileName, real_array _table, integer_array _columns,
    modelica_integer _smoothness, modelica_integer _extrapolation, modelica_boolean _verboseRead);
modelica_real omc_Modelica_Blocks_Tables_Internal_getTable1DValue(threadData_t *threadData, modelica_complex _tableID,
    modelica_integer _icol, modelica_real _u);

#endif
