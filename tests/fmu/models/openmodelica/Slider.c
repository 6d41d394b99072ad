/* Main simulation file of Slider, in the style of OpenModelica's generated code: relations of the
   input and of the velocity, as RELATIONHYSTERESIS macros and relationhysteresis calls. */
#include "Slider_model.h"

/* realVars: 0 x, 1 v, 2 der(x), 3 der(v), 4 F, 5 Ff, 6 u; realParameter: 0 m, 1 mu, 2 d, 3 Fmax */

void Slider_setupDataStruc(DATA *data, threadData_t *threadData)
{
  data->modelData->nStates = 2;
  data->modelData->nVariablesReal = 7;
  data->modelData->nParametersReal = 4;
  data->modelData->nLinearSystems = 0;
  data->modelData->nNonLinearSystems = 0;
  data->modelData->nZeroCrossings = Slider_NRELATIONS;
  data->modelData->nRelations = Slider_NRELATIONS;
}

/*
equation index: 1
type: SIMPLE_ASSIGN
$DER.x = v
*/
void Slider_eqFunction_1(DATA *data, threadData_t *threadData)
{
  TRACE_PUSH
  const int equationIndexes[2] = {1,1};
  data->localData[0]->realVars[2] /* der(x) STATE_DER */ = data->localData[0]->realVars[1] /* v STATE(1) */;
  TRACE_POP
}

/*
equation index: 2
type: SIMPLE_ASSIGN
F = if u > Fmax then Fmax else if u < -Fmax then -Fmax else u
*/
void Slider_eqFunction_2(DATA *data, threadData_t *threadData)
{
  TRACE_PUSH
  const int equationIndexes[2] = {1,2};
  modelica_boolean tmp0;
  modelica_boolean tmp1;
  modelica_boolean tmp2;
  modelica_real tmp3;
  RELATIONHYSTERESIS(tmp0, data->localData[0]->realVars[6] /* u variable */, data->simulationInfo->realParameter[3] /* Fmax PARAM */, 0, Greater);
  tmp2 = (modelica_boolean)tmp0;
  if(tmp2)
  {
    tmp3 = data->simulationInfo->realParameter[3] /* Fmax PARAM */;
  }
  else
  {
    RELATIONHYSTERESIS(tmp1, data->localData[0]->realVars[6] /* u variable */, (-data->simulationInfo->realParameter[3] /* Fmax PARAM */), 1, Less);
    tmp3 = (tmp1?(-data->simulationInfo->realParameter[3] /* Fmax PARAM */):data->localData[0]->realVars[6] /* u variable */);
  }
  data->localData[0]->realVars[4] /* F variable */ = tmp3;
  TRACE_POP
}

/*
equation index: 3
type: SIMPLE_ASSIGN
Ff = mu * (if v > 0.0 then 1.0 else if v < 0.0 then -1.0 else 0.0)
*/
void Slider_eqFunction_3(DATA *data, threadData_t *threadData)
{
  TRACE_PUSH
  const int equationIndexes[2] = {1,3};
  modelica_boolean tmp4;
  modelica_boolean tmp5;
  relationhysteresis(data, &tmp4, data->localData[0]->realVars[1] /* v STATE(1) */, 0.0, 2, Greater, GreaterZC);
  relationhysteresis(data, &tmp5, data->localData[0]->realVars[1] /* v STATE(1) */, 0.0, 3, Less, LessZC);
  data->localData[0]->realVars[5] /* Ff variable */ = (data->simulationInfo->realParameter[1] /* mu PARAM */) * ((tmp4?1.0:(tmp5?-1.0:0.0)));
  TRACE_POP
}

/*
equation index: 4
type: SIMPLE_ASSIGN
$DER.v = (F - Ff - d * v) / m
*/
void Slider_eqFunction_4(DATA *data, threadData_t *threadData)
{
  TRACE_PUSH
  const int equationIndexes[2] = {1,4};
  data->localData[0]->realVars[3] /* der(v) STATE_DER */ = DIVISION_SIM(data->localData[0]->realVars[4] /* F variable */ - data->localData[0]->realVars[5] /* Ff variable */ - ((data->simulationInfo->realParameter[2] /* d PARAM */) * (data->localData[0]->realVars[1] /* v STATE(1) */)),data->simulationInfo->realParameter[0] /* m PARAM */,"m",equationIndexes);
  TRACE_POP
}

static void (*const Slider_odeEquations[4])(DATA *, threadData_t *) = {
  Slider_eqFunction_1,
  Slider_eqFunction_2,
  Slider_eqFunction_3,
  Slider_eqFunction_4
};

int Slider_functionODE(DATA *data, threadData_t *threadData)
{
  TRACE_PUSH
  int id;
  for (id = 0; id < 4; id++) {
    Slider_odeEquations[id](data, threadData);
  }
  TRACE_POP
  return 0;
}

int Slider_function_ZeroCrossings(DATA *data, threadData_t *threadData, double *gout)
{
  TRACE_PUSH
  modelica_boolean tmp0;
  tmp0 = GreaterZC(data->localData[0]->realVars[6] /* u variable */, data->simulationInfo->realParameter[3] /* Fmax PARAM */, data->simulationInfo->storedRelations[0]);
  gout[0] = (tmp0) ? 1 : -1;
  tmp0 = LessZC(data->localData[0]->realVars[6] /* u variable */, (-data->simulationInfo->realParameter[3] /* Fmax PARAM */), data->simulationInfo->storedRelations[1]);
  gout[1] = (tmp0) ? 1 : -1;
  tmp0 = GreaterZC(data->localData[0]->realVars[1] /* v STATE(1) */, 0.0, data->simulationInfo->storedRelations[2]);
  gout[2] = (tmp0) ? 1 : -1;
  tmp0 = LessZC(data->localData[0]->realVars[1] /* v STATE(1) */, 0.0, data->simulationInfo->storedRelations[3]);
  gout[3] = (tmp0) ? 1 : -1;
  TRACE_POP
  return 0;
}
