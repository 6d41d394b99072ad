<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Heater" guid="{8e2b9f4c-1d3a-4b7e-9c5f-0a6d2e8f1b3c}"
    generationTool="OpenModelica Compiler (style of; fmireach test model)" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="Heater">
    <SourceFiles>
      <File name="Heater.c"/>
      <File name="Heater_functions.c"/>
      <File name="Heater_FMU.c"/>
      <File name="omc_runtime.c"/>
      <File name="fmi2Wrapper.c"/>
      <File name="fmi2Unsupported.c"/>
    </SourceFiles>
  </ModelExchange>
  <ModelVariables>
    <ScalarVariable name="T" valueReference="0" causality="local" variability="continuous" initial="exact"><Real start="30"/></ScalarVariable>
    <ScalarVariable name="der(T)" valueReference="1" causality="local" variability="continuous"><Real derivative="1"/></ScalarVariable>
    <ScalarVariable name="P" valueReference="2" causality="local" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="loss" valueReference="3" causality="local" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="u" valueReference="4" causality="input" variability="continuous"><Real start="0.5" min="-0.5" max="1.5"/></ScalarVariable>
    <ScalarVariable name="C" valueReference="5" causality="parameter" variability="fixed"><Real start="4"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Derivatives><Unknown index="2"/></Derivatives>
  </ModelStructure>
</fmiModelDescription>
