/* Linear systems of TwoMass: equation 4 (unknowns a, F):
     m1 * a + F = u - k * x - k3 * x^3 - c * v
     m2 * a - F = 0                                    */
#include "TwoMass_model.h"

void setLinearMatrixA4(void *inData, threadData_t *threadData, void *systemData)
{
  const int equationIndexes[2] = {1,4};
  DATA *data = (DATA *) inData;
  LINEAR_SYSTEM_DATA *linearSystemData = (LINEAR_SYSTEM_DATA *) systemData;
  linearSystemData->setAElement(0, 0, data->simulationInfo->realParameter[2] /* m1 PARAM */, 0, linearSystemData, threadData);
  linearSystemData->setAElement(0, 1, 1.0, 1, linearSystemData, threadData);
  linearSystemData->setAElement(1, 0, data->simulationInfo->realParameter[3] /* m2 PARAM */, 2, linearSystemData, threadData);
  linearSystemData->setAElement(1, 1, -1.0, 3, linearSystemData, threadData);
}

void setLinearVectorb4(void *inData, threadData_t *threadData, void *systemData)
{
  const int equationIndexes[2] = {1,4};
  DATA *data = (DATA *) inData;
  LINEAR_SYSTEM_DATA *linearSystemData = (LINEAR_SYSTEM_DATA *) systemData;
  modelica_real tmp0;
  tmp0 = data->localData[0]->realVars[0] /* x STATE(1) */;
  linearSystemData->setBElement(0, data->localData[0]->realVars[6] /* u variable */
      - (data->simulationInfo->realParameter[0] /* k PARAM */) * (data->localData[0]->realVars[0] /* x STATE(1) */)
      - (data->simulationInfo->realParameter[1] /* k3 PARAM */) * ((tmp0 * tmp0) * tmp0)
      - (data->simulationInfo->realParameter[5] /* c PARAM */) * (data->localData[0]->realVars[1] /* v STATE(1) */),
      linearSystemData, threadData);
  linearSystemData->setBElement(1, 0.0, linearSystemData, threadData);
}

void TwoMass_initialLinearSystem(int nLinearSystems, LINEAR_SYSTEM_DATA *linearSystemData)
{
  linearSystemData[0].equationIndex = 4;
  linearSystemData[0].size = 2;
  linearSystemData[0].setA = setLinearMatrixA4;
  linearSystemData[0].setb = setLinearVectorb4;
}
