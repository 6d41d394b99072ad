<?xml version="1.0" encoding="UTF-8"?>
<fmiBuildDescription fmiVersion="3.0">
  <BuildConfiguration modelIdentifier="RLC">
    <SourceFileSet language="C99">
      <SourceFile name="dsmodel.c"/>
      <SourceFile name="dsmodel_fmu.c"/>
      <SourceFile name="fmi3Wrapper.c"/>
      <SourceFile name="fmi3Unsupported.c"/>
    </SourceFileSet>
  </BuildConfiguration>
</fmiBuildDescription>
