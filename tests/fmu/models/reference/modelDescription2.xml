<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Pendulum" guid="{6d2f0a60-5c1e-4d4b-9a43-7c1f3b0b2a11}"
    generationTool="fmireach test models (Reference FMUs layout)" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="Pendulum" providesDirectionalDerivative="true">
    <SourceFiles>
      <File name="all.c"/>
    </SourceFiles>
  </ModelExchange>
  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="theta" valueReference="1" causality="local" variability="continuous" initial="exact"><Real start="0.5"/></ScalarVariable>
    <ScalarVariable name="der(theta)" valueReference="2" causality="local" variability="continuous"><Real derivative="2"/></ScalarVariable>
    <ScalarVariable name="omega" valueReference="3" causality="local" variability="continuous" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="der(omega)" valueReference="4" causality="local" variability="continuous"><Real derivative="4"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="5" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="g" valueReference="6" causality="parameter" variability="fixed"><Real start="9.81"/></ScalarVariable>
    <ScalarVariable name="L" valueReference="7" causality="parameter" variability="fixed"><Real start="1.25"/></ScalarVariable>
    <ScalarVariable name="m" valueReference="8" causality="parameter" variability="fixed"><Real start="0.5"/></ScalarVariable>
    <ScalarVariable name="d" valueReference="9" causality="parameter" variability="tunable"><Real start="0.1"/></ScalarVariable>
    <ScalarVariable name="energy" valueReference="10" causality="output" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="n" valueReference="11" causality="parameter" variability="fixed"><Integer start="3"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="11"/></Outputs>
    <Derivatives><Unknown index="3"/><Unknown index="5"/></Derivatives>
    <InitialUnknowns><Unknown index="11"/><Unknown index="3"/><Unknown index="5"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
