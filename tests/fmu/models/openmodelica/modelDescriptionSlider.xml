<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Slider" guid="{5d0e6c1a-7f3b-4c62-9a0e-8b1f2d3c4e5a}"
    generationTool="OpenModelica Compiler (style of; fmireach test model)" numberOfEventIndicators="4">
  <ModelExchange modelIdentifier="Slider">
    <SourceFiles>
      <File name="Slider.c"/>
      <File name="Slider_FMU.c"/>
      <File name="omc_runtime.c"/>
      <File name="fmi2Wrapper.c"/>
      <File name="fmi2Unsupported.c"/>
    </SourceFiles>
  </ModelExchange>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="local" variability="continuous" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="v" valueReference="1" causality="local" variability="continuous" initial="exact"><Real start="0.5"/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="2" causality="local" variability="continuous"><Real derivative="1"/></ScalarVariable>
    <ScalarVariable name="der(v)" valueReference="3" causality="local" variability="continuous"><Real derivative="2"/></ScalarVariable>
    <ScalarVariable name="F" valueReference="4" causality="local" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="Ff" valueReference="5" causality="local" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="u" valueReference="6" causality="input" variability="continuous"><Real start="0" min="-2" max="2"/></ScalarVariable>
    <ScalarVariable name="m" valueReference="7" causality="parameter" variability="fixed"><Real start="2"/></ScalarVariable>
    <ScalarVariable name="mu" valueReference="8" causality="parameter" variability="fixed"><Real start="0.4"/></ScalarVariable>
    <ScalarVariable name="d" valueReference="9" causality="parameter" variability="fixed"><Real start="0.3"/></ScalarVariable>
    <ScalarVariable name="Fmax" valueReference="10" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Derivatives><Unknown index="3"/><Unknown index="4"/></Derivatives>
  </ModelStructure>
</fmiModelDescription>
