<?xml version="1.0" encoding="UTF-8"?>
<!-- x' = -x + u, x(0) = 1 as a model-exchange-only FMU (faulty_me.c) that
     misbehaves on purpose for the isolation tests (master/tests/isolation.rs). -->
<fmiModelDescription fmiVersion="2.0" modelName="faulty_me" guid="{5c0e4d1a-faul-ty00-me00-000000000001}" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="faulty_me" canGetAndSetFMUstate="true" completedIntegratorStepNotNeeded="true"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output" variability="continuous" initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="1" causality="local" variability="continuous"><Real derivative="1"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="2" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="crash_time" valueReference="3" causality="parameter" variability="fixed" description="crash (crash_kind) in fmi2GetDerivatives from this time on; negative: never"><Real start="-1"/></ScalarVariable>
    <ScalarVariable name="crash_kind" valueReference="0" causality="parameter" variability="fixed" description="1 segfault, 2 abort, 3 hang"><Integer start="1"/></ScalarVariable>
    <ScalarVariable name="fail_restore" valueReference="1" causality="parameter" variability="tunable" description="fmi2SetFMUstate returns fmi2Error"><Integer start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="2" dependencies="1 3"/>
    </Derivatives>
  </ModelStructure>
</fmiModelDescription>
