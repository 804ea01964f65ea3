<?xml version="1.0" encoding="UTF-8"?>
<!-- Signals3: modelDescription.xml of the FMI 3.0 C test FMU signals3.c (see there). -->
<fmiModelDescription fmiVersion="3.0" modelName="Signals3" instantiationToken="{5d0c7e3a-signals3-fmu-test-0001}"
  description="variables of the FMI 3.0 types, termination and early return on request (test FMU in C)"
  generationTool="hand-written" version="1.0" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="signals3" canHandleVariableCommunicationStepSize="true"
    canBeInstantiatedOnlyOncePerProcess="false" needsExecutionTool="false" hasEventMode="false"/>
  <UnitDefinitions>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <EnumerationType name="Mode">
      <Item name="slow" value="1"/>
      <Item name="fast" value="2"/>
      <Item name="far" value="5000000000" description="beyond int32"/>
    </EnumerationType>
  </TypeDefinitions>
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
    <Int64 name="i64_in" valueReference="12" causality="input" variability="discrete" start="9007199254740993" description="2^53 + 1 by default"/>
    <Int64 name="i64_out" valueReference="13" causality="output" variability="discrete" initial="calculated" description="i64_in + i64_step steps at the step start"/>
    <Int64 name="i64_step" valueReference="14" causality="parameter" variability="fixed" start="1"/>
    <UInt64 name="u64_in" valueReference="15" causality="input" variability="discrete" start="9223372036854775809" description="2^63 + 1 by default"/>
    <UInt64 name="u64_out" valueReference="16" causality="output" variability="discrete" initial="calculated" description="u64_in + steps at the step start (modulo 2^64)"/>
    <Int8 name="i8_in" valueReference="17" causality="input" variability="discrete" start="0"/>
    <Int8 name="i8_out" valueReference="18" causality="output" variability="discrete" initial="calculated" description="-i8_in at the step start (-128 stays -128)"/>
    <Float32 name="f32_in" valueReference="19" causality="input" variability="continuous" start="0"/>
    <Float32 name="f32_out" valueReference="20" causality="output" variability="discrete" initial="calculated" description="f32_in / 3 in float32 at the step start"/>
    <Enumeration name="e_in" valueReference="21" declaredType="Mode" causality="input" variability="discrete" start="1"/>
    <Enumeration name="e_out" valueReference="22" declaredType="Mode" causality="output" variability="discrete" initial="calculated" description="e_in at the step start"/>
    <Float64 name="early_at" valueReference="23" causality="parameter" variability="fixed" unit="s" start="-1" description="return early here (negative: never)"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies=""/>
    <Output valueReference="4" dependencies=""/>
    <Output valueReference="6" dependencies=""/>
    <Output valueReference="8" dependencies=""/>
    <Output valueReference="11" dependencies=""/>
    <Output valueReference="13" dependencies=""/>
    <Output valueReference="16" dependencies=""/>
    <Output valueReference="18" dependencies=""/>
    <Output valueReference="20" dependencies=""/>
    <Output valueReference="22" dependencies=""/>
    <InitialUnknown valueReference="2" dependencies="1"/>
    <InitialUnknown valueReference="4" dependencies="3"/>
    <InitialUnknown valueReference="6" dependencies="5"/>
    <InitialUnknown valueReference="8" dependencies="7 9"/>
    <InitialUnknown valueReference="11" dependencies=""/>
    <InitialUnknown valueReference="13" dependencies="12 14"/>
    <InitialUnknown valueReference="16" dependencies="15"/>
    <InitialUnknown valueReference="18" dependencies="17"/>
    <InitialUnknown valueReference="20" dependencies="19"/>
    <InitialUnknown valueReference="22" dependencies="21"/>
  </ModelStructure>
</fmiModelDescription>
