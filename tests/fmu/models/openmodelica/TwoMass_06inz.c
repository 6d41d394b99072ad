/* Initialization of TwoMass: parameters bound by equations (c = 2 zeta sqrt(k (m1 + m2))). */
#include "TwoMass_model.h"

int TwoMass_updateBoundParameters(DATA *data, threadData_t *threadData)
{
  TRACE_PUSH
  const int equationIndexes[2] = {1,9};
  modelica_real tmp1;
  tmp1 = (data->simulationInfo->realParameter[0] /* k PARAM */) * (data->simulationInfo->realParameter[2] /* m1 PARAM */ + data->simulationInfo->realParameter[3] /* m2 PARAM */);
  if (!(tmp1 >= 0.0)) {
    throwStreamPrint(threadData, "Model error: Argument of sqrt(k * (m1 + m2)) was %g should be >= 0", tmp1);
  }
  data->simulationInfo->realParameter[5] /* c PARAM */ = (2.0) * ((data->simulationInfo->realParameter[4] /* zeta PARAM */) * (sqrt(tmp1)));
  TRACE_POP
  return 0;
}
