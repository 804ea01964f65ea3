<?xml version="1.0" encoding="UTF-8"?>
<!-- Signals: modelDescription.xml of the C test FMU signals.c (see there). -->
<fmiModelDescription fmiVersion="2.0" modelName="Signals" guid="{8c4e2a61-signals-fmu-test-0001}"
  description="a variable of every type, a feedthrough, termination and discard on request (test FMU in C)"
  generationTool="hand-written" version="1.2" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="signals" canHandleVariableCommunicationStepSize="true"
    canBeInstantiatedOnlyOncePerProcess="false" needsExecutionTool="false"/>
  <UnitDefinitions>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Level">
      <Enumeration>
        <Item name="low" value="1"/>
        <Item name="mid" value="2"/>
        <Item name="high" value="3"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.05"/>
  <ModelVariables>
    <ScalarVariable name="r_in" valueReference="0" causality="input" variability="continuous" description="Real input"><Real unit="N" start="0"/></ScalarVariable>
    <ScalarVariable name="r_out" valueReference="1" causality="output" variability="discrete" initial="calculated" description="2 r_in at the step start"><Real unit="N"/></ScalarVariable>
    <ScalarVariable name="r_direct" valueReference="2" causality="output" variability="continuous" initial="calculated" description="3 r_in + i_in now (direct feedthrough)"><Real unit="N"/></ScalarVariable>
    <ScalarVariable name="clock" valueReference="3" causality="output" variability="discrete" initial="calculated" description="time reached"><Real unit="s"/></ScalarVariable>
    <ScalarVariable name="stop_at" valueReference="4" causality="parameter" variability="fixed" initial="exact" description="end the simulation here (negative: never)"><Real unit="s" start="-1"/></ScalarVariable>
    <ScalarVariable name="discard_at" valueReference="5" causality="parameter" variability="fixed" initial="exact" description="refuse to step past this time (negative: never)"><Real unit="s" start="-1"/></ScalarVariable>
    <ScalarVariable name="i_in" valueReference="0" causality="input" variability="discrete" description="Integer input"><Integer start="0"/></ScalarVariable>
    <ScalarVariable name="i_out" valueReference="1" causality="output" variability="discrete" initial="calculated" description="i_in + steps at the step start"><Integer/></ScalarVariable>
    <ScalarVariable name="steps" valueReference="2" causality="output" variability="discrete" initial="calculated" description="steps taken"><Integer/></ScalarVariable>
    <ScalarVariable name="e_in" valueReference="3" causality="input" variability="discrete" description="Enumeration input"><Enumeration declaredType="Level" start="1"/></ScalarVariable>
    <ScalarVariable name="e_out" valueReference="4" causality="output" variability="discrete" initial="calculated" description="e_in at the step start"><Enumeration declaredType="Level"/></ScalarVariable>
    <ScalarVariable name="b_in" valueReference="0" causality="input" variability="discrete" description="Boolean input"><Boolean start="false"/></ScalarVariable>
    <ScalarVariable name="b_out" valueReference="1" causality="output" variability="discrete" initial="calculated" description="not b_in at the step start"><Boolean/></ScalarVariable>
    <ScalarVariable name="s_in" valueReference="0" causality="input" variability="discrete" description="String input"><String start=""/></ScalarVariable>
    <ScalarVariable name="s_out" valueReference="1" causality="output" variability="discrete" initial="calculated" description="label then s_in at the step start"><String/></ScalarVariable>
    <ScalarVariable name="label" valueReference="2" causality="parameter" variability="fixed" initial="exact" description="prefix of s_out"><String start="got "/></ScalarVariable>
    <ScalarVariable name="warn_from" valueReference="6" causality="parameter" variability="fixed" initial="exact" description="return fmi2Warning from steps, fmi2GetReal and fmi2SetReal past this time (negative: never)"><Real unit="s" start="-1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies="1 7"/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="13" dependencies=""/>
      <Unknown index="15" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2" dependencies="1"/>
      <Unknown index="3" dependencies="1 7"/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="8" dependencies="7"/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="11" dependencies="10"/>
      <Unknown index="13" dependencies="12"/>
      <Unknown index="15" dependencies="14 16"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
