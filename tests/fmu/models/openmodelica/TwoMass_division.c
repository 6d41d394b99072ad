/* TwoMass written with OpenModelica's guarded division instead of a linear system. */
#include "TwoMass_model.h"

void TwoMass_setupDataStruc(DATA *data, threadData_t *threadData)
{
  data->modelData->nStates = 2;
  data->modelData->nVariablesReal = 7;
  data->modelData->nParametersReal = 6;
  data->modelData->nLinearSystems = 0;
}

int TwoMass_functionODE(DATA *data, threadData_t *threadData)
{
  TRACE_PUSH
  const int equationIndexes[2] = {1,7};
  modelica_real tmp0;
  tmp0 = data->localData[0]->realVars[0] /* x STATE(1) */;
  data->localData[0]->realVars[2] /* der(x) STATE_DER */ = data->localData[0]->realVars[1] /* v STATE(1) */;
  data->localData[0]->realVars[4] /* a variable */ = DIVISION_SIM(data->localData[0]->realVars[6] /* u */
      - (data->simulationInfo->realParameter[0]) * tmp0 - (data->simulationInfo->realParameter[1]) * ((tmp0 * tmp0) * tmp0)
      - (data->simulationInfo->realParameter[5]) * (data->localData[0]->realVars[1]),
      data->simulationInfo->realParameter[2] + data->simulationInfo->realParameter[3], "m1 + m2", equationIndexes);
  data->localData[0]->realVars[3] /* der(v) STATE_DER */ = data->localData[0]->realVars[4] /* a variable */;
  TRACE_POP
  return 0;
}
