/* FMI 2.0 entry points the OpenModelica- and Dymola-style test models do not support: each
   reports fmi2Error (3). The loader binds every function of the standard by name. */
#define UNSUPPORTED(name) int name(void) { return 3; }
UNSUPPORTED(fmi2GetInteger)
UNSUPPORTED(fmi2SetInteger)
UNSUPPORTED(fmi2GetBoolean)
UNSUPPORTED(fmi2SetBoolean)
UNSUPPORTED(fmi2GetString)
UNSUPPORTED(fmi2SetString)
UNSUPPORTED(fmi2GetFMUstate)
UNSUPPORTED(fmi2SetFMUstate)
UNSUPPORTED(fmi2FreeFMUstate)
UNSUPPORTED(fmi2SerializedFMUstateSize)
UNSUPPORTED(fmi2SerializeFMUstate)
UNSUPPORTED(fmi2DeSerializeFMUstate)
UNSUPPORTED(fmi2GetDirectionalDerivative)
