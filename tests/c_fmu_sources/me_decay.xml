<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="me_decay" guid="{me-decay-1}" numberOfEventIndicators="0"
                     variableNamingConvention="structured">
  <ModelExchange modelIdentifier="me_decay"/>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output" variability="continuous" initial="exact"
                    description="the decaying state"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="1" causality="local" variability="continuous"><Real derivative="1"/></ScalarVariable>
    <ScalarVariable name="a" valueReference="2" causality="parameter" variability="fixed"
                    description="decay rate (1/s)"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="t_mark" valueReference="3" causality="parameter" variability="fixed"
                    description="the time event, which halves x (s; negative: none)"><Real start="-1"/></ScalarVariable>
    <ScalarVariable name="mark_time" valueReference="4" causality="output" variability="discrete" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="mark_x" valueReference="5" causality="output" variability="discrete" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="fail_at" valueReference="6" causality="parameter" variability="fixed"
                    description="fmi2GetDerivatives fails from this time on (s)"><Real start="1e300"/></ScalarVariable>
    <ScalarVariable name="event_every" valueReference="7" causality="parameter" variability="fixed"
                    description="a step event every so many solver steps (0: none)"><Integer start="0"/></ScalarVariable>
    <ScalarVariable name="max_steps" valueReference="8" causality="parameter" variability="fixed"
                    description="terminate at this solver step (0: never)"><Integer start="0"/></ScalarVariable>
    <ScalarVariable name="steps" valueReference="9" causality="output" variability="discrete" initial="exact"><Integer start="0"/></ScalarVariable>
    <ScalarVariable name="events" valueReference="10" causality="output" variability="discrete" initial="exact"><Integer start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1"/><Unknown index="5"/><Unknown index="6"/><Unknown index="10"/><Unknown index="11"/>
    </Outputs>
    <Derivatives>
      <Unknown index="2"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="2"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
