/* The runtime pieces the OpenModelica-style test model calls: a dense linear solver behind
   solve_linear_system (Gaussian elimination with partial pivoting), the relations and the error reporters. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include "simulation_data.h"

static void setAElement(int row, int col, double value, int nth, void *systemData, threadData_t *threadData) {
    LINEAR_SYSTEM_DATA *system = systemData;
    (void)nth; (void)threadData;
    system->A[row * system->size + col] = value;
}

static void setBElement(int row, double value, void *systemData, threadData_t *threadData) {
    LINEAR_SYSTEM_DATA *system = systemData;
    (void)threadData;
    system->b[row] = value;
}

int solve_linear_system(DATA *data, threadData_t *threadData, int sysNumber, double *aux_x) {
    LINEAR_SYSTEM_DATA *system = &data->simulationInfo->linearSystemData[sysNumber];
    long n = system->size;
    double *A = system->A, *b = system->b;
    system->setAElement = setAElement;
    system->setBElement = setBElement;
    system->setA(data, threadData, system);
    system->setb(data, threadData, system);
    for (long col = 0; col < n; col++) {
        long pivot = col;
        for (long r = col + 1; r < n; r++) if (fabs(A[r * n + col]) > fabs(A[pivot * n + col])) pivot = r;
        if (A[pivot * n + col] == 0) return 1;
        for (long k = 0; k < n; k++) { double t = A[col * n + k]; A[col * n + k] = A[pivot * n + k]; A[pivot * n + k] = t; }
        double t = b[col]; b[col] = b[pivot]; b[pivot] = t;
        for (long r = col + 1; r < n; r++) {
            double f = A[r * n + col] / A[col * n + col];
            for (long k = col; k < n; k++) A[r * n + k] -= f * A[col * n + k];
            b[r] -= f * b[col];
        }
    }
    for (long r = n - 1; r >= 0; r--) {
        double s = b[r];
        for (long k = r + 1; k < n; k++) s -= A[r * n + k] * aux_x[k];
        aux_x[r] = s / A[r * n + r];
    }
    return 0;
}

int solve_nonlinear_system(DATA *data, threadData_t *threadData, int sysNumber) {
    (void)data; (void)threadData; (void)sysNumber;
    return 1;
}

/* The zero-crossing hysteresis, relative to the sides' size. */
#define HYSTERESIS(a, b) (1e-10 * fmax(1.0, fmax(fabs(a), fabs(b))))

modelica_boolean Less(double a, double b) { return a < b; }
modelica_boolean LessEq(double a, double b) { return a <= b; }
modelica_boolean Greater(double a, double b) { return a > b; }
modelica_boolean GreaterEq(double a, double b) { return a >= b; }
modelica_boolean LessZC(double a, double b, modelica_boolean stored) {
    return stored ? a - b < HYSTERESIS(a, b) : a - b < -HYSTERESIS(a, b);
}
modelica_boolean LessEqZC(double a, double b, modelica_boolean stored) {
    return stored ? a - b <= HYSTERESIS(a, b) : a - b <= -HYSTERESIS(a, b);
}
modelica_boolean GreaterZC(double a, double b, modelica_boolean stored) {
    return stored ? a - b > -HYSTERESIS(a, b) : a - b > HYSTERESIS(a, b);
}
modelica_boolean GreaterEqZC(double a, double b, modelica_boolean stored) {
    return stored ? a - b >= -HYSTERESIS(a, b) : a - b >= HYSTERESIS(a, b);
}

void throwStreamPrint(threadData_t *threadData, const char *format, ...) {
    (void)threadData;
    fprintf(stderr, "%s\n", format);
    abort();
}

void infoStreamPrint(int stream, int indent, const char *format, ...) { (void)stream; (void)indent; (void)format; }

double division_error_equation_time(threadData_t *threadData, const int *equation, double time, const char *msg) {
    (void)threadData; (void)equation; (void)time;
    fprintf(stderr, "division by zero: %s\n", msg);
    abort();
}
