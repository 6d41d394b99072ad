<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Pendulum" instantiationToken="{6d2f0a60-5c1e-4d4b-9a43-7c1f3b0b2a11}"
    generationTool="fmireach test models (Reference FMUs layout)">
  <ModelExchange modelIdentifier="Pendulum"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="theta" valueReference="1" causality="local" variability="continuous" initial="exact" start="0.5"/>
    <Float64 name="der(theta)" valueReference="2" causality="local" variability="continuous" derivative="1"/>
    <Float64 name="omega" valueReference="3" causality="local" variability="continuous" initial="exact" start="0"/>
    <Float64 name="der(omega)" valueReference="4" causality="local" variability="continuous" derivative="3"/>
    <Float64 name="u" valueReference="5" causality="input" variability="continuous" start="0"/>
    <Float64 name="g" valueReference="6" causality="parameter" variability="fixed" start="9.81"/>
    <Float64 name="L" valueReference="7" causality="parameter" variability="fixed" start="1.25"/>
    <Float64 name="m" valueReference="8" causality="parameter" variability="fixed" start="0.5"/>
    <Float64 name="d" valueReference="9" causality="parameter" variability="tunable" start="0.1"/>
    <Float64 name="energy" valueReference="10" causality="output" variability="continuous"/>
    <Int32 name="n" valueReference="11" causality="parameter" variability="fixed" start="3"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="10"/>
    <ContinuousStateDerivative valueReference="2"/>
    <ContinuousStateDerivative valueReference="4"/>
    <InitialUnknown valueReference="10"/>
    <InitialUnknown valueReference="2"/>
    <InitialUnknown valueReference="4"/>
  </ModelStructure>
</fmiModelDescription>
