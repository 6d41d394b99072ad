<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="BouncingBall" guid="{1c2f4a4e-8d4b-4f0e-9b1c-5e0b6d9a7c31}"
    generationTool="fmireach test models (Reference FMUs layout)" numberOfEventIndicators="1">
  <ModelExchange modelIdentifier="BouncingBall">
    <SourceFiles>
      <File name="all.c"/>
      <File name="fmi2Unsupported.c"/>
    </SourceFiles>
  </ModelExchange>
  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="h" valueReference="1" causality="output" variability="continuous" initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="der(h)" valueReference="2" causality="local" variability="continuous"><Real derivative="2"/></ScalarVariable>
    <ScalarVariable name="v" valueReference="3" causality="output" variability="continuous" initial="exact"><Real start="0" reinit="true"/></ScalarVariable>
    <ScalarVariable name="der(v)" valueReference="4" causality="local" variability="continuous"><Real derivative="4"/></ScalarVariable>
    <ScalarVariable name="g" valueReference="5" causality="parameter" variability="fixed"><Real start="-9.81"/></ScalarVariable>
    <ScalarVariable name="e" valueReference="6" causality="parameter" variability="tunable"><Real start="0.7" min="0.5" max="1"/></ScalarVariable>
    <ScalarVariable name="v_min" valueReference="7" causality="parameter" variability="fixed"><Real start="0.1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2"/><Unknown index="4"/></Outputs>
    <Derivatives><Unknown index="3"/><Unknown index="5"/></Derivatives>
    <InitialUnknowns><Unknown index="2"/><Unknown index="4"/><Unknown index="3"/><Unknown index="5"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
