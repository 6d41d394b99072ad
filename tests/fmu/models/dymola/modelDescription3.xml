<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="RLC" instantiationToken="{5d7e0c2a-7a1b-4f38-9a52-8c0f4e6b1d23}"
    generationTool="Dymola (style of; fmireach test model)">
  <ModelExchange modelIdentifier="RLC"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="i" valueReference="33554432" causality="local" variability="continuous" initial="exact" start="0"/>
    <Float64 name="vC" valueReference="33554433" causality="local" variability="continuous" initial="exact" start="1"/>
    <Float64 name="der(i)" valueReference="587202560" causality="local" variability="continuous" derivative="33554432"/>
    <Float64 name="der(vC)" valueReference="587202561" causality="local" variability="continuous" derivative="33554433"/>
    <Float64 name="vS" valueReference="352321536" causality="input" variability="continuous" start="0"/>
    <Float64 name="L" valueReference="16777216" causality="parameter" variability="fixed" start="0.5"/>
    <Float64 name="C" valueReference="16777217" causality="parameter" variability="fixed" start="0.2"/>
    <Float64 name="R0" valueReference="16777218" causality="parameter" variability="fixed" start="1.5"/>
    <Float64 name="alpha" valueReference="16777219" causality="parameter" variability="fixed" start="0.1"/>
    <Float64 name="R" valueReference="905969664" causality="local" variability="continuous"/>
    <Float64 name="vOut" valueReference="335544320" causality="output" variability="continuous"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="335544320"/>
    <ContinuousStateDerivative valueReference="587202560"/>
    <ContinuousStateDerivative valueReference="587202561"/>
    <InitialUnknown valueReference="587202560"/>
    <InitialUnknown valueReference="587202561"/>
    <InitialUnknown valueReference="335544320"/>
  </ModelStructure>
</fmiModelDescription>
