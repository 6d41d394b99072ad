<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="RLC" guid="{5d7e0c2a-7a1b-4f38-9a52-8c0f4e6b1d23}"
    generationTool="Dymola (style of; fmireach test model)" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="RLC">
    <SourceFiles>
      <File name="dsmodel.c"/>
      <File name="dsmodel_fmu.c"/>
      <File name="fmi2Wrapper.c"/>
      <File name="fmi2Unsupported.c"/>
    </SourceFiles>
  </ModelExchange>
  <ModelVariables>
    <ScalarVariable name="i" valueReference="33554432" causality="local" variability="continuous" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="vC" valueReference="33554433" causality="local" variability="continuous" initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="der(i)" valueReference="587202560" causality="local" variability="continuous"><Real derivative="1"/></ScalarVariable>
    <ScalarVariable name="der(vC)" valueReference="587202561" causality="local" variability="continuous"><Real derivative="2"/></ScalarVariable>
    <ScalarVariable name="vS" valueReference="352321536" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="L" valueReference="16777216" causality="parameter" variability="fixed"><Real start="0.5"/></ScalarVariable>
    <ScalarVariable name="C" valueReference="16777217" causality="parameter" variability="fixed"><Real start="0.2"/></ScalarVariable>
    <ScalarVariable name="R0" valueReference="16777218" causality="parameter" variability="fixed"><Real start="1.5"/></ScalarVariable>
    <ScalarVariable name="alpha" valueReference="16777219" causality="parameter" variability="fixed"><Real start="0.1"/></ScalarVariable>
    <ScalarVariable name="R" valueReference="905969664" causality="local" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="vOut" valueReference="335544320" causality="output" variability="continuous"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="11"/></Outputs>
    <Derivatives><Unknown index="3"/><Unknown index="4"/></Derivatives>
    <InitialUnknowns><Unknown index="3"/><Unknown index="4"/><Unknown index="11"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
