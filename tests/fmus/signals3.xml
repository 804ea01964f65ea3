<?xml version="1.0" encoding="UTF-8"?>
<!-- Signals3: modelDescription.xml of the FMI 3.0 C test FMU signals3.c (see there). -->
<fmiModelDescription fmiVersion="3.0" modelName="Signals3" instantiationToken="{5d0c7e3a-signals3-fmu-test-0001}"
  description="a variable of each exchanged FMI 3.0 type, termination on request (test FMU in C)"
  generationTool="hand-written" version="1.0" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="signals3" canHandleVariableCommunicationStepSize="true"
    canBeInstantiatedOnlyOncePerProcess="false" needsExecutionTool="false" hasEventMode="false"/>
  <UnitDefinitions>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.05"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="r_in" valueReference="1" causality="input" variability="continuous" unit="N" start="0"/>
    <Float64 name="r_out" valueReference="2" causality="output" variability="discrete" initial="calculated" unit="N" description="2 r_in at the step start"/>
    <Int32 name="i_in" valueReference="3" causality="input" variability="discrete" start="0"/>
    <Int32 name="i_out" valueReference="4" causality="output" variability="discrete" initial="calculated" description="i_in + steps at the step start"/>
    <Boolean name="b_in" valueReference="5" causality="input" variability="discrete" start="false"/>
    <Boolean name="b_out" valueReference="6" causality="output" variability="discrete" initial="calculated" description="not b_in at the step start"/>
    <String name="s_in" valueReference="7" causality="input" variability="discrete"><Start value=""/></String>
    <String name="s_out" valueReference="8" causality="output" variability="discrete" initial="calculated" description="label then s_in at the step start"/>
    <String name="label" valueReference="9" causality="parameter" variability="fixed"><Start value="got "/></String>
    <Float64 name="stop_at" valueReference="10" causality="parameter" variability="fixed" unit="s" start="-1" description="end the simulation here (negative: never)"/>
    <Int32 name="steps" valueReference="11" causality="output" variability="discrete" initial="calculated" description="steps taken"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies=""/>
    <Output valueReference="4" dependencies=""/>
    <Output valueReference="6" dependencies=""/>
    <Output valueReference="8" dependencies=""/>
    <Output valueReference="11" dependencies=""/>
    <InitialUnknown valueReference="2" dependencies="1"/>
    <InitialUnknown valueReference="4" dependencies="3"/>
    <InitialUnknown valueReference="6" dependencies="5"/>
    <InitialUnknown valueReference="8" dependencies="7 9"/>
    <InitialUnknown valueReference="11" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>
