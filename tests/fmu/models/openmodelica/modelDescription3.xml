<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="TwoMass" instantiationToken="{0b7c5f43-2a55-4d8e-a4a4-3d6f0c2e9a71}"
    generationTool="OpenModelica Compiler (style of; fmireach test model)">
  <ModelExchange modelIdentifier="TwoMass"/>
  <ModelVariables>
    <Float64 name="time" valueReference="100" causality="independent" variability="continuous"/>
    <Float64 name="x" valueReference="0" causality="local" variability="continuous" initial="exact" start="0.1"/>
    <Float64 name="v" valueReference="1" causality="local" variability="continuous" initial="exact" start="0"/>
    <Float64 name="der(x)" valueReference="2" causality="local" variability="continuous" derivative="0"/>
    <Float64 name="der(v)" valueReference="3" causality="local" variability="continuous" derivative="1"/>
    <Float64 name="a" valueReference="4" causality="local" variability="continuous"/>
    <Float64 name="F" valueReference="5" causality="output" variability="continuous"/>
    <Float64 name="u" valueReference="6" causality="input" variability="continuous" start="0"/>
    <Float64 name="k" valueReference="7" causality="parameter" variability="fixed" start="4"/>
    <Float64 name="k3" valueReference="8" causality="parameter" variability="fixed" start="0.5"/>
    <Float64 name="m1" valueReference="9" causality="parameter" variability="fixed" start="1"/>
    <Float64 name="m2" valueReference="10" causality="parameter" variability="fixed" start="3"/>
    <Float64 name="zeta" valueReference="11" causality="parameter" variability="fixed" start="0.2"/>
    <Float64 name="c" valueReference="12" causality="calculatedParameter" variability="fixed" initial="calculated"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="5"/>
    <ContinuousStateDerivative valueReference="2"/>
    <ContinuousStateDerivative valueReference="3"/>
    <InitialUnknown valueReference="2"/>
    <InitialUnknown valueReference="3"/>
    <InitialUnknown valueReference="5"/>
    <InitialUnknown valueReference="12"/>
  </ModelStructure>
</fmiModelDescription>
