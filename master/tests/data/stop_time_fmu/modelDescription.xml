<?xml version="1.0" encoding="UTF-8"?>
<!-- x' = -x as a co-simulation FMU that integrates to an announced stop time on its
     first fmi2DoStep, as OpenModelica 1.13's co-simulation FMUs do (stop_time_fmu.c). -->
<fmiModelDescription fmiVersion="2.0" modelName="stop_time_fmu" guid="{5f0c1d2e-31a4-4b6e-9c1a-000000000031}" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="stop_time_fmu" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output" variability="continuous" initial="exact"><Real start="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
