<?xml version="1.0" encoding="UTF-8"?>
<!-- A first-order lag M v' + B v = f with a step of f at t_step (lag_me.c): the
     closed-form case of the model-exchange accuracy tests. -->
<fmiModelDescription fmiVersion="2.0" modelName="lag_me" guid="{7d1b5b0e-05c0-4e00-9a1e-000000000003}" numberOfEventIndicators="1">
  <ModelExchange modelIdentifier="lag_me" canGetAndSetFMUstate="true" completedIntegratorStepNotNeeded="true"/>
  <ModelVariables>
    <ScalarVariable name="M" valueReference="0" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="B" valueReference="1" causality="parameter" variability="fixed"><Real start="10"/></ScalarVariable>
    <ScalarVariable name="F" valueReference="2" causality="parameter" variability="fixed"><Real start="10"/></ScalarVariable>
    <ScalarVariable name="t_step" valueReference="3" causality="parameter" variability="fixed"><Real start="0.1"/></ScalarVariable>
    <ScalarVariable name="v" valueReference="4" causality="output" variability="continuous" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="der(v)" valueReference="5" causality="local" variability="continuous"><Real derivative="5"/></ScalarVariable>
    <ScalarVariable name="f" valueReference="6" causality="local" variability="discrete"><Real/></ScalarVariable>
    <ScalarVariable name="strict_stop" valueReference="0" causality="parameter" variability="fixed" description="refuse fmi2SetTime after an announced stop time"><Boolean start="false"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="6" dependencies="5"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="6" dependencies="1 2 3 4"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
