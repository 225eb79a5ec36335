<?xml version="1.0" encoding="UTF-8"?>
<!-- A co-simulation FMU whose Real and Integer variables share value references, as
     Dymola and other tools number each base type from 0 or 1 (FMI 2.0.4 section
     2.2.7: a value reference is unique only within its base type). shared_vr.c.
     y = 2 x + n and m = n + 1, both direct feedthrough. n has no start value on
     purpose (the master's unconnected-input check must see it, not x's setting). -->
<fmiModelDescription fmiVersion="2.0" modelName="shared_vr" guid="{5a2e0c3e-9b1f-4c55-8d3e-000000000003}">
  <CoSimulation modelIdentifier="shared_vr" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="n" valueReference="0" causality="input" variability="discrete"><Integer/></ScalarVariable>
    <ScalarVariable name="m" valueReference="1" causality="output" variability="discrete"><Integer/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies="1 3"/>
      <Unknown index="4" dependencies="3"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2" dependencies="1 3"/>
      <Unknown index="4" dependencies="3"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
