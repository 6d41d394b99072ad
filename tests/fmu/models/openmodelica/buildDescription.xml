<?xml version="1.0" encoding="UTF-8"?>
<fmiBuildDescription fmiVersion="3.0">
  <BuildConfiguration modelIdentifier="TwoMass">
    <SourceFileSet language="C99">
      <SourceFile name="TwoMass.c"/>
      <SourceFile name="TwoMass_03lsy.c"/>
      <SourceFile name="TwoMass_06inz.c"/>
      <SourceFile name="TwoMass_FMU.c"/>
      <SourceFile name="omc_runtime.c"/>
      <SourceFile name="fmi3Wrapper.c"/>
      <SourceFile name="fmi3Unsupported.c"/>
    </SourceFileSet>
  </BuildConfiguration>
</fmiBuildDescription>
