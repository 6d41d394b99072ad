/* Main simulation file of Heater, in the style of OpenModelica's generated code: two CombiTable1Ds
   with literal data, constructed as external objects when the parameters are bound. */
#include "Heater_model.h"
#include "Heater_literals.h"

/* realVars: 0 T, 1 der(T), 2 P, 3 loss, 4 u; realParameter: 0 C */
static int Heater_columns[1] = {2};

void Heater_setupDataStruc(DATA *data, threadData_t *threadData)
{
  data->modelData->nStates = 1;
  data->modelData->nVariablesReal = 5;
  data->modelData->nParametersReal = 1;
  data->modelData->nLinearSystems = 0;
  data->modelData->nNonLinearSystems = 0;
  data->modelData->nZeroCrossings = 0;
  data->modelData->nRelations = 0;
}

/*
equation index: 7
type: SIMPLE_ASSIGN
power.tableID = Modelica.Blocks.Types.ExternalCombiTable1D.constructor("NoName", "NoName", {{0.0, 0.0}, {0.5, 0.8}, {1.0, 1.2}}, {2}, Modelica.Blocks.Types.Smoothness.LinearSegments, Modelica.Blocks.Types.Extrapolation.HoldLastPoint, false)
*/
static void Heater_eqFunction_7(DATA *data, threadData_t *threadData)
{
  TRACE_PUSH
  const int equationIndexes[2] = {1,7};
  integer_array tmp0;
  integer_array_create(&tmp0, Heater_columns, 1, (_index_t)1);
  data->simulationInfo->extObjs[0] = omc_Modelica_Blocks_Types_ExternalCombiTable1D_constructor(threadData, "NoName", "NoName", _OMC_LIT0, tmp0, 1, 1, 0);
  TRACE_POP
}

/*
equation index: 8
type: SIMPLE_ASSIGN
loss.tableID = Modelica.Blocks.Types.ExternalCombiTable1D.constructor("NoName", "NoName", {{0.0, 0.0}, {20.0, 0.5}, {40.0, 1.5}, {60.0, 3.0}}, {2}, Modelica.Blocks.Types.Smoothness.LinearSegments, Modelica.Blocks.Types.Extrapolation.LastTwoPoints, false)
*/
static void Heater_eqFunction_8(DATA *data, threadData_t *threadData)
{
  TRACE_PUSH
  const int equationIndexes[2] = {1,8};
  integer_array tmp1;
  integer_array_create(&tmp1, Heater_columns, 1, (_index_t)1);
  data->simulationInfo->extObjs[1] = omc_Modelica_Blocks_Types_ExternalCombiTable1D_constructor(threadData, "NoName", "NoName", _OMC_LIT1, tmp1, 1, 2, 0);
  TRACE_POP
}

int Heater_updateBoundParameters(DATA *data, threadData_t *threadData)
{
  TRACE_PUSH
  Heater_eqFunction_7(data, threadData);
  Heater_eqFunction_8(data, threadData);
  TRACE_POP
  return 0;
}

/*
equation index: 1
type: SIMPLE_ASSIGN
P = Modelica.Blocks.Tables.Internal.getTable1DValue(power.tableID, 1, u)
*/
void Heater_eqFunction_1(DATA *data, threadData_t *threadData)
{
  TRACE_PUSH
  const int equationIndexes[2] = {1,1};
  data->localData[0]->realVars[2] /* P variable */ = omc_Modelica_Blocks_Tables_Internal_getTable1DValue(threadData, data->simulationInfo->extObjs[0], ((modelica_integer) 1), data->localData[0]->realVars[4] /* u variable */);
  TRACE_POP
}

/*
equation index: 2
type: SIMPLE_ASSIGN
loss = Modelica.Blocks.Tables.Internal.getTable1DValue(loss.tableID, 1, T)
*/
void Heater_eqFunction_2(DATA *data, threadData_t *threadData)
{
  TRACE_PUSH
  const int equationIndexes[2] = {1,2};
  data->localData[0]->realVars[3] /* loss variable */ = omc_Modelica_Blocks_Tables_Internal_getTable1DValue(threadData, data->simulationInfo->extObjs[1], ((modelica_integer) 1), data->localData[0]->realVars[0] /* T STATE(1) */);
  TRACE_POP
}

/*
equation index: 3
type: SIMPLE_ASSIGN
$DER.T = (P - loss) / C
*/
void Heater_eqFunction_3(DATA *data, threadData_t *threadData)
{
  TRACE_PUSH
  const int equationIndexes[2] = {1,3};
  data->localData[0]->realVars[1] /* der(T) STATE_DER */ = DIVISION_SIM(data->localData[0]->realVars[2] /* P variable */ - data->localData[0]->realVars[3] /* loss variable */,data->simulationInfo->realParameter[0] /* C PARAM */,"C",equationIndexes);
  TRACE_POP
}

int Heater_functionODE(DATA *data, threadData_t *threadData)
{
  TRACE_PUSH
  Heater_eqFunction_1(data, threadData);
  Heater_eqFunction_2(data, threadData);
  Heater_eqFunction_3(data, threadData);
  TRACE_POP
  return 0;
}
