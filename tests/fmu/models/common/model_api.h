/* The small interface each OpenModelica- or Dymola-style test model implements in its glue file;
   fmi2Wrapper.c and fmi3Wrapper.c turn it into the FMI 2.0 and 3.0 model-exchange APIs. */
#ifndef MODEL_API_H
#define MODEL_API_H

#include <stddef.h>

extern const char *const model_token;  /* the GUID / instantiation token */
extern const size_t model_nx;          /* number of continuous states */

void *model_new(void);                 /* an instance holding its start values */
void model_free(void *model);
void model_initialize(void *model);    /* computes what initialisation binds (parameters) */
int model_set_real(void *model, unsigned vr, double value);   /* 0 on success */
int model_get_real(void *model, unsigned vr, double *value);  /* 0 on success */
void model_set_time(void *model, double time);
void model_set_states(void *model, const double x[], size_t nx);
void model_get_states(void *model, double x[], size_t nx);
void model_derivatives(void *model, double dx[], size_t nx);

#ifdef MODEL_EVENTS
void model_enter_event_mode(void *model);
int model_new_discrete_states(void *model);  /* nonzero: another pass is needed */
void model_enter_continuous_time_mode(void *model);
void model_event_indicators(void *model, double z[], size_t nz);
#endif

#endif
