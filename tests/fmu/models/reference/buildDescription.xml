<?xml version="1.0" encoding="UTF-8"?>
<fmiBuildDescription fmiVersion="3.0">
  <BuildConfiguration modelIdentifier="Pendulum">
    <SourceFileSet language="C99">
      <SourceFile name="all.c"/>
      <SourceFile name="fmi3Unsupported.c"/>
    </SourceFileSet>
  </BuildConfiguration>
</fmiBuildDescription>
