<?xml version="1.0" encoding="UTF-8"?>
<!-- SimpleVehicle: modelDescription.xml of the C test FMU simple_vehicle.c (see there). -->
<fmiModelDescription fmiVersion="2.0" modelName="SimpleVehicle" guid="{4b1e0c39-6d2a-4f58-9a27-simplevehicle1}"
  description="3-DOF surge/heave/yaw vehicle with four X-layout thrusters (test FMU in C)"
  generationTool="hand-written" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="simple_vehicle" canHandleVariableCommunicationStepSize="true"
    canBeInstantiatedOnlyOncePerProcess="false" needsExecutionTool="false"/>
  <UnitDefinitions>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
    <Unit name="N.m.s"><BaseUnit kg="1" m="2" s="-1"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="100" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="thrust_fs" valueReference="0" causality="input" variability="continuous" description="thrust command, front-starboard thruster"><Real unit="N" start="0"/></ScalarVariable>
    <ScalarVariable name="thrust_fp" valueReference="1" causality="input" variability="continuous" description="thrust command, front-port thruster"><Real unit="N" start="0"/></ScalarVariable>
    <ScalarVariable name="thrust_ap" valueReference="2" causality="input" variability="continuous" description="thrust command, aft-port thruster"><Real unit="N" start="0"/></ScalarVariable>
    <ScalarVariable name="thrust_as" valueReference="3" causality="input" variability="continuous" description="thrust command, aft-starboard thruster"><Real unit="N" start="0"/></ScalarVariable>
    <ScalarVariable name="north" valueReference="4" causality="output" variability="continuous" initial="calculated" description="north position"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="east" valueReference="5" causality="output" variability="continuous" initial="calculated" description="east position"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="down" valueReference="6" causality="output" variability="continuous" initial="calculated" description="depth"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="heading" valueReference="7" causality="output" variability="continuous" initial="calculated" description="heading (yaw angle)"><Real unit="rad"/></ScalarVariable>
    <ScalarVariable name="surge_speed" valueReference="8" causality="output" variability="continuous" initial="calculated" description="surge velocity"><Real unit="m/s"/></ScalarVariable>
    <ScalarVariable name="heave_speed" valueReference="9" causality="output" variability="continuous" initial="calculated" description="heave velocity"><Real unit="m/s"/></ScalarVariable>
    <ScalarVariable name="yaw_rate" valueReference="10" causality="output" variability="continuous" initial="calculated" description="yaw rate"><Real unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="mass_surge" valueReference="11" causality="parameter" variability="fixed" initial="exact" description="mass in surge, with added mass"><Real unit="kg" start="1"/></ScalarVariable>
    <ScalarVariable name="mass_heave" valueReference="12" causality="parameter" variability="fixed" initial="exact" description="mass in heave, with added mass"><Real unit="kg" start="1"/></ScalarVariable>
    <ScalarVariable name="inertia_yaw" valueReference="13" causality="parameter" variability="fixed" initial="exact" description="inertia in yaw, with added inertia"><Real unit="kg.m2" start="1"/></ScalarVariable>
    <ScalarVariable name="damping_surge" valueReference="14" causality="parameter" variability="fixed" initial="exact" description="linear damping in surge"><Real unit="N.s/m" start="1"/></ScalarVariable>
    <ScalarVariable name="damping_heave" valueReference="15" causality="parameter" variability="fixed" initial="exact" description="linear damping in heave"><Real unit="N.s/m" start="1"/></ScalarVariable>
    <ScalarVariable name="damping_yaw" valueReference="16" causality="parameter" variability="fixed" initial="exact" description="linear damping in yaw"><Real unit="N.m.s" start="1"/></ScalarVariable>
    <ScalarVariable name="tilt" valueReference="17" causality="parameter" variability="fixed" initial="exact" description="thruster tilt in the body x-z plane"><Real unit="rad" start="0.5"/></ScalarVariable>
    <ScalarVariable name="arm_x" valueReference="18" causality="parameter" variability="fixed" initial="exact" description="thruster arm along body x"><Real unit="m" start="0.1"/></ScalarVariable>
    <ScalarVariable name="arm_y" valueReference="19" causality="parameter" variability="fixed" initial="exact" description="thruster arm along body y"><Real unit="m" start="0.1"/></ScalarVariable>
    <ScalarVariable name="thrust_max" valueReference="20" causality="parameter" variability="fixed" initial="exact" description="thrust limit of each thruster (symmetric)"><Real unit="N" start="10"/></ScalarVariable>
    <ScalarVariable name="north0" valueReference="21" causality="parameter" variability="fixed" initial="exact" description="initial north position"><Real unit="m" start="0"/></ScalarVariable>
    <ScalarVariable name="east0" valueReference="22" causality="parameter" variability="fixed" initial="exact" description="initial east position"><Real unit="m" start="0"/></ScalarVariable>
    <ScalarVariable name="down0" valueReference="23" causality="parameter" variability="fixed" initial="exact" description="initial depth"><Real unit="m" start="0"/></ScalarVariable>
    <ScalarVariable name="heading0" valueReference="24" causality="parameter" variability="fixed" initial="exact" description="initial heading"><Real unit="rad" start="0"/></ScalarVariable>
    <ScalarVariable name="surge0" valueReference="25" causality="parameter" variability="fixed" initial="exact" description="initial surge velocity"><Real unit="m/s" start="0"/></ScalarVariable>
    <ScalarVariable name="steps" valueReference="0" causality="output" variability="discrete" initial="calculated" description="number of steps taken"><Integer/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="27"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="27"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
