<?xml version="1.0" encoding="UTF-8"?>
<fmiBuildDescription fmiVersion="3.0">
  <BuildConfiguration modelIdentifier="Pendulum">
    <SourceFileSet language="C99">
      <SourceFile name="model.c"/>
      <SourceFile name="equations.c"/>
      <SourceFile name="fmi3Functions.c"/>
      <SourceFile name="fmi3Unsupported.c"/>
    </SourceFileSet>
  </BuildConfiguration>
</fmiBuildDescription>
