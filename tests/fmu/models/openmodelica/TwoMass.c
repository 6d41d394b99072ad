/* Main simulation file of TwoMass, in the style of OpenModelica's generated code. */
#include "TwoMass_model.h"

/* realVars: 0 x, 1 v, 2 der(x), 3 der(v), 4 a, 5 F, 6 u; realParameter: 0 k, 1 k3, 2 m1, 3 m2, 4 zeta, 5 c */
static const int TwoMass_stateIndex[2] = {0, 1};

void TwoMass_setupDataStruc(DATA *data, threadData_t *threadData)
{
  data->modelData->nStates = 2;
  data->modelData->nVariablesReal = 7;
  data->modelData->nParametersReal = 6;
  data->modelData->nLinearSystems = 1;
  data->modelData->nNonLinearSystems = 0;
  data->modelData->nZeroCrossings = 0;
}

/*
equation index: 1
type: SIMPLE_ASSIGN
$DER.x = v
*/
void TwoMass_eqFunction_1(DATA *data, threadData_t *threadData)
{
  TRACE_PUSH
  const int equationIndexes[2] = {1,1};
  data->localData[0]->realVars[2] /* der(x) STATE_DER */ = data->localData[0]->realVars[TwoMass_stateIndex[1]] /* v STATE(1) */;
  TRACE_POP
}

/*
equation index: 4
type: LINEAR
torn linear system for {a, F}
*/
void TwoMass_eqFunction_4(DATA *data, threadData_t *threadData)
{
  TRACE_PUSH
  const int equationIndexes[2] = {1,4};
  int retValue;
  double aux_x[2] = { data->localData[0]->realVars[4] /* a variable */, data->localData[0]->realVars[5] /* F variable */ };
  retValue = solve_linear_system(data, threadData, 0, &aux_x[0]);
  if (retValue > 0) {
    throwStreamPrint(threadData, "Solving linear system 4 failed at time=%.15g.", data->localData[0]->timeValue);
  }
  data->localData[0]->realVars[4] /* a variable */ = aux_x[0];
  data->localData[0]->realVars[5] /* F variable */ = aux_x[1];
  TRACE_POP
}

/*
equation index: 5
type: SIMPLE_ASSIGN
$DER.v = a
*/
void TwoMass_eqFunction_5(DATA *data, threadData_t *threadData)
{
  TRACE_PUSH
  const int equationIndexes[2] = {1,5};
  data->localData[0]->realVars[3] /* der(v) STATE_DER */ = data->localData[0]->realVars[4] /* a variable */;
  TRACE_POP
}

static void (*const TwoMass_odeEquations[3])(DATA *, threadData_t *) = {
  TwoMass_eqFunction_1,
  TwoMass_eqFunction_4,
  TwoMass_eqFunction_5
};

static void functionODE_system0(DATA *data, threadData_t *threadData)
{
  int id;
  for (id = 0; id < 3; id++) {
    TwoMass_odeEquations[id](data, threadData);
  }
}

int TwoMass_functionLocalKnownVars(DATA *data, threadData_t *threadData)
{
  TRACE_PUSH
  TRACE_POP
  return 0;
}

int TwoMass_functionODE(DATA *data, threadData_t *threadData)
{
  TRACE_PUSH
  TwoMass_functionLocalKnownVars(data, threadData);
  functionODE_system0(data, threadData);
  TRACE_POP
  return 0;
}
