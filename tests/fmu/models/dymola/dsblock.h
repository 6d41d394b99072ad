/* Definitions the Dymola-style test model uses, in the spirit of Dymola's dsblock/dsutil
   headers (written for the tests): the DYN* access macros and the guarded division. */
#ifndef DSBLOCK_H
#define DSBLOCK_H

#define DYMOLA_STATIC static
#define DYNTime Time_
#define DYNX(a, i) a[i]

double DymosimDivisionError(const char *numerator, const char *denominator);

#define divmacro(a, as, b, bs) ((b) == 0 ? DymosimDivisionError(as, bs) : (a) / (b))

#define NX_ 2
#define NU_ 1
#define NP_ 4
#define NW_ 2
#define NY_ 1

int equations_(double Time_, const double X_[], double F_[], const double U_[], const double DP_[],
               double W_[], double Y_[]);

#endif
