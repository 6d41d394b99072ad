/* Functions of Heater: the library's table functions, as OpenModelica writes them over
   ModelicaStandardTables (the external C library, not shipped in the sources). */
#include "Heater_model.h"

modelica_complex omc_Modelica_Blocks_Types_ExternalCombiTable1D_constructor(threadData_t *threadData,
    modelica_string _tableName, modelica_string _fileName, real_array _table, integer_array _columns,
    modelica_integer _smoothness, modelica_integer _extrapolation, modelica_boolean _verboseRead)
{
  void *_table_c89;
  void *_columns_c89;
  void *_externalCombiTable1D_ext;
  _table_c89 = (void*) data_of_real_c89_array(&(_table));
  _columns_c89 = (void*) data_of_integer_c89_array(&(_columns));
  _externalCombiTable1D_ext = ModelicaStandardTables_CombiTable1D_init2(_fileName, _tableName, (const double*) _table_c89, size_of_dimension_base_array(_table, 1), size_of_dimension_base_array(_table, 2), (const int*) _columns_c89, size_of_dimension_base_array(_columns, 1), (int)_smoothness, (int)_extrapolation, (int)_verboseRead);
  return (modelica_complex)_externalCombiTable1D_ext;
}

modelica_real omc_Modelica_Blocks_Tables_Internal_getTable1DValue(threadData_t *threadData, modelica_complex _tableID,
    modelica_integer _icol, modelica_real _u)
{
  void * _tableID_ext;
  int _icol_ext;
  double _u_ext;
  double _y_ext;
  _tableID_ext = (void *)_tableID;
  _icol_ext = (int)_icol;
  _u_ext = (double)_u;
  _y_ext = ModelicaStandardTables_CombiTable1D_getValue(_tableID_ext, _icol_ext, _u_ext);
  return (modelica_real)_y_ext;
}
