<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="me_bouncing_ball" guid="{me-bouncing-ball-1}"
                     numberOfEventIndicators="1" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="me_bouncing_ball" completedIntegratorStepNotNeeded="true"/>
  <DefaultExperiment startTime="0" stopTime="3" stepSize="0.1"/>
  <ModelVariables>
    <ScalarVariable name="h" valueReference="0" causality="output" variability="continuous" initial="exact"
                    description="height"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="v" valueReference="1" causality="output" variability="continuous" initial="exact"
                    description="velocity"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="der(h)" valueReference="2" causality="local" variability="continuous"><Real derivative="1"/></ScalarVariable>
    <ScalarVariable name="der(v)" valueReference="3" causality="local" variability="continuous"><Real derivative="2"/></ScalarVariable>
    <ScalarVariable name="g" valueReference="4" causality="parameter" variability="fixed"><Real start="9.81"/></ScalarVariable>
    <ScalarVariable name="e" valueReference="5" causality="parameter" variability="tunable"><Real start="0.5"/></ScalarVariable>
    <ScalarVariable name="t_mark" valueReference="6" causality="parameter" variability="fixed"><Real start="0.35"/></ScalarVariable>
    <ScalarVariable name="last_bounce" valueReference="7" causality="output" variability="discrete" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="mark_time" valueReference="8" causality="output" variability="discrete" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="mark_height" valueReference="9" causality="output" variability="discrete" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="max_bounces" valueReference="10" causality="parameter" variability="fixed"><Integer start="1000"/></ScalarVariable>
    <ScalarVariable name="bounces" valueReference="11" causality="output" variability="discrete" initial="exact"><Integer start="0"/></ScalarVariable>
    <ScalarVariable name="chatter" valueReference="12" causality="parameter" variability="fixed"
                    description="1: the time event's event iteration never converges"><Integer start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1"/><Unknown index="2"/><Unknown index="8"/><Unknown index="9"/><Unknown index="10"/><Unknown index="12"/>
    </Outputs>
    <Derivatives>
      <Unknown index="3"/><Unknown index="4"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="3"/><Unknown index="4"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
