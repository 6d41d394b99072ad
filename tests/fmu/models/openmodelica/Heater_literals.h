/* The literal tables of Heater: breakpoints in the first column, values in the second. */
static _index_t _OMC_LIT0_dims[2] = {3, 2};
static const modelica_real _OMC_LIT0_data[6] = {0.0, 0.0, 0.5, 0.8, 1.0, 1.2};
static base_array_t const _OMC_LIT0 = {
  2, _OMC_LIT0_dims, (void*) _OMC_LIT0_data, (modelica_boolean) 0
};
static _index_t _OMC_LIT1_dims[2] = {4, 2};
static const modelica_real _OMC_LIT1_data[8] = {0.0, 0.0, 20.0, 0.5, 40.0, 1.5, 60.0, 3.0};
static base_array_t const _OMC_LIT1 = {
  2, _OMC_LIT1_dims, (void*) _OMC_LIT1_data, (modelica_boolean) 0
};
