/* A small stand-in for the OpenModelica simulation runtime's data structures, written for the
   tests: the members the generated model code touches, with the runtime's names. */
#ifndef SIMULATION_DATA_H
#define SIMULATION_DATA_H

#include <stddef.h>

typedef double modelica_real;
typedef long modelica_integer;
typedef signed char modelica_boolean;

typedef struct threadData_s { int unused; } threadData_t;

/* The runtime's arrays (real_array, integer_array), external objects and strings. */
typedef long _index_t;
typedef struct base_array_s {
    int ndims;
    _index_t *dim_size;
    void *data;
    modelica_boolean flexible;
} base_array_t;
typedef base_array_t real_array;
typedef base_array_t integer_array;
typedef void *modelica_complex;
typedef const char *modelica_string;

typedef struct LINEAR_SYSTEM_DATA {
    void (*setA)(void *data, threadData_t *threadData, void *systemData);
    void (*setb)(void *data, threadData_t *threadData, void *systemData);
    void (*setAElement)(int row, int col, double value, int nth, void *systemData, threadData_t *threadData);
    void (*setBElement)(int row, double value, void *systemData, threadData_t *threadData);
    long size;
    long equationIndex;
    double *A;
    double *b;
} LINEAR_SYSTEM_DATA;

typedef struct NONLINEAR_SYSTEM_DATA {
    void (*residualFunc)(void *data, const double *x, double *f, const int *flag);
    long size;
    long equationIndex;
} NONLINEAR_SYSTEM_DATA;

typedef struct SIMULATION_DATA {
    double timeValue;
    modelica_real *realVars;
    modelica_integer *integerVars;
    modelica_boolean *booleanVars;
} SIMULATION_DATA;

typedef struct MODEL_DATA {
    long nStates;
    long nVariablesReal;
    long nParametersReal;
    long nLinearSystems;
    long nNonLinearSystems;
    long nZeroCrossings;
    long nRelations;
} MODEL_DATA;

typedef struct SIMULATION_INFO {
    modelica_real *realParameter;
    modelica_real *inputVars;
    LINEAR_SYSTEM_DATA *linearSystemData;
    NONLINEAR_SYSTEM_DATA *nonlinearSystemData;
    long needToIterate;
    long discreteCall;
    long initial;
    long solveContinuous;
    modelica_boolean *relations;       /* the relations as last computed */
    modelica_boolean *relationsPre;    /* their values at the last event: what continuous-time calls read */
    modelica_boolean *storedRelations; /* their values before the event iteration: the hysteresis' side */
    modelica_complex *extObjs;         /* external objects: the tables */
} SIMULATION_INFO;

typedef struct DATA {
    SIMULATION_DATA **localData;
    MODEL_DATA *modelData;
    SIMULATION_INFO *simulationInfo;
} DATA;

#define TRACE_PUSH
#define TRACE_POP

int solve_linear_system(DATA *data, threadData_t *threadData, int sysNumber, double *aux_x);
int solve_nonlinear_system(DATA *data, threadData_t *threadData, int sysNumber);
void throwStreamPrint(threadData_t *threadData, const char *format, ...);
void infoStreamPrint(int stream, int indent, const char *format, ...);
double division_error_equation_time(threadData_t *threadData, const int *equation, double time, const char *msg);

/* The runtime's relations: plain, and with the zero-crossing hysteresis that keeps a relation on the
   side it was on (stored) until its two sides are apart by more than the hysteresis. */
modelica_boolean Less(double a, double b);
modelica_boolean LessEq(double a, double b);
modelica_boolean Greater(double a, double b);
modelica_boolean GreaterEq(double a, double b);
modelica_boolean LessZC(double a, double b, modelica_boolean stored);
modelica_boolean LessEqZC(double a, double b, modelica_boolean stored);
modelica_boolean GreaterZC(double a, double b, modelica_boolean stored);
modelica_boolean GreaterEqZC(double a, double b, modelica_boolean stored);

/* A relation of the model equations, as the runtime evaluates one: computed while initialising,
   its value of the last event in continuous time, recomputed (with hysteresis) during an event. */
#define RELATIONHYSTERESIS(res, exp1, exp2, index, op_w) \
  do { \
    if (data->simulationInfo->initial) { \
      (res) = op_w((exp1), (exp2)); \
      data->simulationInfo->relations[index] = (res); \
    } else if (data->simulationInfo->discreteCall == 0 || data->simulationInfo->solveContinuous) { \
      (res) = data->simulationInfo->relationsPre[index]; \
    } else { \
      (res) = op_w##ZC((exp1), (exp2), data->simulationInfo->storedRelations[index]); \
      data->simulationInfo->relations[index] = (res); \
    } \
  } while (0)

/* The same as a function, the form newer runtimes generate. */
static inline void relationhysteresis(DATA *data, modelica_boolean *res, double exp1, double exp2, int index,
                                      modelica_boolean (*op_w)(double, double),
                                      modelica_boolean (*op_w_zc)(double, double, modelica_boolean))
{
  SIMULATION_INFO *info = data->simulationInfo;
  if (info->initial) {
    *res = op_w(exp1, exp2);
    info->relations[index] = *res;
  } else if (info->discreteCall == 0 || info->solveContinuous) {
    *res = info->relationsPre[index];
  } else {
    *res = op_w_zc(exp1, exp2, info->storedRelations[index]);
    info->relations[index] = *res;
  }
}

void integer_array_create(integer_array *dest, int *data, int ndims, ...);
void *data_of_real_c89_array(const real_array *a);
void *data_of_integer_c89_array(const integer_array *a);
_index_t size_of_dimension_base_array(const base_array_t a, int i);
/* ModelicaStandardTables' 1-D table: a matrix whose first column holds the breakpoints. */
void *ModelicaStandardTables_CombiTable1D_init2(const char *fileName, const char *tableName, const double *table,
                                                size_t nRow, size_t nColumn, const int *columns, size_t nCols,
                                                int smoothness, int extrapolation, int verbose);
double ModelicaStandardTables_CombiTable1D_getValue(void *tableID, int icol, double u);

#define DIVISION_SIM(a, b, msg, equation) \
    (((b) != 0) ? ((a) / (b)) : division_error_equation_time(threadData, equation, data->localData[0]->timeValue, msg))

#endif
