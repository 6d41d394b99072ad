/* A small stand-in for the OpenModelica simulation runtime's data structures, written for the
   tests: the members the generated model code touches, with the runtime's names. */
#ifndef SIMULATION_DATA_H
#define SIMULATION_DATA_H

#include <stddef.h>

typedef double modelica_real;
typedef long modelica_integer;
typedef signed char modelica_boolean;

typedef struct threadData_s { int unused; } threadData_t;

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
} MODEL_DATA;

typedef struct SIMULATION_INFO {
    modelica_real *realParameter;
    modelica_real *inputVars;
    LINEAR_SYSTEM_DATA *linearSystemData;
    NONLINEAR_SYSTEM_DATA *nonlinearSystemData;
    long needToIterate;
    long discreteCall;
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

#define DIVISION_SIM(a, b, msg, equation) \
    (((b) != 0) ? ((a) / (b)) : division_error_equation_time(threadData, equation, data->localData[0]->timeValue, msg))

#endif
