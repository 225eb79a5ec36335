<?xml version="1.0" encoding="UTF-8"?>
<!-- x' = A x + u, y = x + u with arrays x, u, y of 2 elements and A 2 x 2,
     an FMI 3.0 model-exchange FMU (array_me.c) that provides directional
     derivatives of its arrays, serialized as FMI 3.0.2 section 2.2.11 says
     (master/tests/model_exchange.rs). -->
<fmiModelDescription fmiVersion="3.0" modelName="array_me" instantiationToken="{array-me-0000-0000-000000000001}">
  <ModelExchange modelIdentifier="array_me" providesDirectionalDerivatives="true" needsCompletedIntegratorStep="false"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="A" valueReference="1" causality="parameter" variability="tunable" start="-1 1 0 -2">
      <Dimension start="2"/>
      <Dimension start="2"/>
    </Float64>
    <Float64 name="x" valueReference="2" causality="output" variability="continuous" initial="exact" start="1 1">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="der(x)" valueReference="3" causality="local" variability="continuous" derivative="2">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="u" valueReference="4" causality="input" variability="continuous" start="0 0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="y" valueReference="5" causality="output" variability="continuous">
      <Dimension start="2"/>
    </Float64>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2"/>
    <Output valueReference="5" dependencies="2 4"/>
    <ContinuousStateDerivative valueReference="3" dependencies="2 4"/>
    <InitialUnknown valueReference="3"/>
    <InitialUnknown valueReference="5"/>
  </ModelStructure>
</fmiModelDescription>
