<?xml version="1.0" encoding="UTF-8"?>
<fmiBuildDescription fmiVersion="3.0">
  <BuildConfiguration modelIdentifier="FingerPlant" description="FMI 2.0 co-simulation and Model Exchange, C99; the FMI 2.0 headers (fmi2Functions.h and friends) are taken from the importing tool; no compiler options are needed (model.h, fmu_common.h and fmu_core.h keep the internal functions out of the exports themselves)">
    <SourceFileSet language="C99">
      <SourceFile name="model.c"/>
      <SourceFile name="fmu_common.c"/>
      <SourceFile name="fmi2_glue.c"/>
      <SourceFile name="fmu_core.c"/>
    </SourceFileSet>
    <Library name="m" description="C math library (libm), needed on Linux"/>
  </BuildConfiguration>
</fmiBuildDescription>
