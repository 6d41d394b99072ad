/* Refusal case: TwoMass whose coupling loop is nonlinear, solved by the runtime's Newton solver. */
#include "TwoMass_model.h"

void TwoMass_setupDataStruc(DATA *data, threadData_t *threadData)
{
  data->modelData->nStates = 2;
  data->modelData->nVariablesReal = 7;
  data->modelData->nParametersReal = 6;
  data->modelData->nLinearSystems = 0;
  data->modelData->nNonLinearSystems = 1;
}

void TwoMass_eqFunction_4(DATA *data, threadData_t *threadData)
{
  TRACE_PUSH
  const int equationIndexes[2] = {1,4};
  int retValue = solve_nonlinear_system(data, threadData, 0);
  if (retValue > 0) {
    throwStreamPrint(threadData, "Solving non-linear system 4 failed.");
  }
  TRACE_POP
}

int TwoMass_functionODE(DATA *data, threadData_t *threadData)
{
  TRACE_PUSH
  data->localData[0]->realVars[2] /* der(x) STATE_DER */ = data->localData[0]->realVars[1] /* v STATE(1) */;
  TwoMass_eqFunction_4(data, threadData);
  data->localData[0]->realVars[3] /* der(v) STATE_DER */ = data->localData[0]->realVars[4] /* a variable */;
  TRACE_POP
  return 0;
}
