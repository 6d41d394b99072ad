/* RLC: a series circuit with a current-dependent resistance, in the style of Dymola's dsmodel.c.
   X_ = {i, vC}, U_ = {vS}, DP_ = {L, C, R0, alpha}, W_ = {R, P}, Y_ = {vOut}. */
#include <math.h>
#include "dsblock.h"

DYMOLA_STATIC const double DymolaSeriesWeights[3] = {0.5, 0.25, 0.25};

int equations_(double Time_, const double X_[], double F_[], const double U_[], const double DP_[],
               double W_[], double Y_[])
{
  int k;
  /* Section of the model equations */
  DYNX(W_, 0) = DYNX(DP_, 2) * (1 + DYNX(DP_, 3) * DYNX(X_, 0) * DYNX(X_, 0));
  DYNX(W_, 1) = 0;
  for (k = 0; k < 3; k++) {
    DYNX(W_, 1) += DymolaSeriesWeights[k] * DYNX(W_, 0) * DYNX(X_, 0) * DYNX(X_, 0);
  }
  DYNX(F_, 0) = divmacro(DYNX(U_, 0) - DYNX(W_, 0) * DYNX(X_, 0) - DYNX(X_, 1), "vS - R*i - vC", DYNX(DP_, 0), "L");
  DYNX(F_, 1) = divmacro(DYNX(X_, 0), "i", DYNX(DP_, 1), "C");
  DYNX(Y_, 0) = DYNX(X_, 1) + 0 * DYNTime;
  return 0;
}
