<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="TwoMass" guid="{0b7c5f43-2a55-4d8e-a4a4-3d6f0c2e9a71}"
    generationTool="OpenModelica Compiler (style of; fmireach test model)" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="TwoMass">
    <SourceFiles>
      <File name="TwoMass.c"/>
      <File name="TwoMass_03lsy.c"/>
      <File name="TwoMass_06inz.c"/>
      <File name="TwoMass_FMU.c"/>
      <File name="omc_runtime.c"/>
      <File name="fmi2Wrapper.c"/>
      <File name="fmi2Unsupported.c"/>
    </SourceFiles>
  </ModelExchange>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="local" variability="continuous" initial="exact"><Real start="0.1"/></ScalarVariable>
    <ScalarVariable name="v" valueReference="1" causality="local" variability="continuous" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="2" causality="local" variability="continuous"><Real derivative="1"/></ScalarVariable>
    <ScalarVariable name="der(v)" valueReference="3" causality="local" variability="continuous"><Real derivative="2"/></ScalarVariable>
    <ScalarVariable name="a" valueReference="4" causality="local" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="F" valueReference="5" causality="output" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="u" valueReference="6" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="k" valueReference="7" causality="parameter" variability="fixed"><Real start="4"/></ScalarVariable>
    <ScalarVariable name="k3" valueReference="8" causality="parameter" variability="fixed"><Real start="0.5"/></ScalarVariable>
    <ScalarVariable name="m1" valueReference="9" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="m2" valueReference="10" causality="parameter" variability="fixed"><Real start="3"/></ScalarVariable>
    <ScalarVariable name="zeta" valueReference="11" causality="parameter" variability="fixed"><Real start="0.2"/></ScalarVariable>
    <ScalarVariable name="c" valueReference="12" causality="calculatedParameter" variability="fixed" initial="calculated"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="6"/></Outputs>
    <Derivatives><Unknown index="3"/><Unknown index="4"/></Derivatives>
    <InitialUnknowns><Unknown index="3"/><Unknown index="4"/><Unknown index="6"/><Unknown index="13"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
