/* The runtime pieces the OpenModelica-style test model calls: a dense linear solver behind
   solve_linear_system (Gaussian elimination with partial pivoting), the relations and the error reporters. */
#include <math.h>
#include <stdio.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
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

void integer_array_create(integer_array *dest, int *data, int ndims, ...) {
    va_list dims;
    dest->ndims = ndims;
    dest->dim_size = calloc((size_t)ndims, sizeof(_index_t));
    va_start(dims, ndims);
    for (int i = 0; i < ndims; i++) dest->dim_size[i] = va_arg(dims, _index_t);
    va_end(dims);
    dest->data = data;
    dest->flexible = 0;
}

void *data_of_real_c89_array(const real_array *a) { return a->data; }
void *data_of_integer_c89_array(const integer_array *a) { return a->data; }
_index_t size_of_dimension_base_array(const base_array_t a, int i) { return a.dim_size[i - 1]; }

/* Linear segments; extrapolation 1 holds the end values, 2 extends the end segments. */
typedef struct {
    double *table;
    size_t nRow, nColumn;
    int *columns;
    int extrapolation;
} Table1D;

void *ModelicaStandardTables_CombiTable1D_init2(const char *fileName, const char *tableName, const double *table,
                                                size_t nRow, size_t nColumn, const int *columns, size_t nCols,
                                                int smoothness, int extrapolation, int verbose) {
    (void)fileName; (void)tableName; (void)smoothness; (void)verbose;
    Table1D *t = calloc(1, sizeof(Table1D));
    t->table = malloc(nRow * nColumn * sizeof(double));
    memcpy(t->table, table, nRow * nColumn * sizeof(double));
    t->columns = malloc(nCols * sizeof(int));
    memcpy(t->columns, columns, nCols * sizeof(int));
    t->nRow = nRow;
    t->nColumn = nColumn;
    t->extrapolation = extrapolation;
    return t;
}

double ModelicaStandardTables_CombiTable1D_getValue(void *tableID, int icol, double u) {
    Table1D *t = tableID;
    size_t n = t->nRow, w = t->nColumn, c = (size_t)t->columns[icol - 1] - 1;
    const double *a = t->table;
    if (t->extrapolation == 1 && u < a[0]) return a[c];
    if (t->extrapolation == 1 && u > a[(n - 1) * w]) return a[(n - 1) * w + c];
    size_t i = 0;
    while (i < n - 2 && u >= a[(i + 1) * w]) i++;
    double x0 = a[i * w], x1 = a[(i + 1) * w], y0 = a[i * w + c], y1 = a[(i + 1) * w + c];
    return y0 + (y1 - y0) * (u - x0) / (x1 - x0);
}
