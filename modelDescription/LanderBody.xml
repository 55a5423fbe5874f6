<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="LanderBody" guid="{63ccf8ef-cbe9-7a23-d3f4-78bc0ea68596}" description="The lander as a 6-DOF rigid body: give it the contact wrench, it gives back its pose and twist (Touchdown.fmu's inputs, by name)" author="Touchdown contributors" version="0.1.0" license="MIT OR Apache-2.0" generationTool="Touchdown fmu_build" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="lander_body" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Lifecycle: instantiation, initialization, reset"/>
    <Category name="logStatusWarning" description="Calls that return fmi2Warning"/>
    <Category name="logStatusError" description="Calls that return fmi2Error or fmi2Fatal (always logged)"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="0.1" stepSize="0.0001"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="lander.pos.x" valueReference="1" description="Position of the centre of mass (the lander frame's origin), world frame" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="lander.pos.y" valueReference="2" description="Position of the centre of mass (the lander frame's origin), world frame" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="lander.pos.z" valueReference="3" description="Position of the centre of mass (the lander frame's origin), world frame (z up)" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="lander.rot.w" valueReference="4" description="Orientation: unit quaternion, lander to world, scalar part" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="lander.rot.x" valueReference="5" description="Orientation: unit quaternion, lander to world, vector part" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="lander.rot.y" valueReference="6" description="Orientation: unit quaternion, lander to world, vector part" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="lander.rot.z" valueReference="7" description="Orientation: unit quaternion, lander to world, vector part" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="lander.vel.x" valueReference="8" description="Velocity of the centre of mass, world frame" causality="output" variability="continuous">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="lander.vel.y" valueReference="9" description="Velocity of the centre of mass, world frame" causality="output" variability="continuous">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="lander.vel.z" valueReference="10" description="Velocity of the centre of mass, world frame" causality="output" variability="continuous">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="lander.omega.x" valueReference="11" description="Angular velocity, world frame" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="lander.omega.y" valueReference="12" description="Angular velocity, world frame" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="lander.omega.z" valueReference="13" description="Angular velocity, world frame" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="contact.force.x" valueReference="101" description="External force on the lander (besides gravity), mean over the coming step, world frame" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="contact.force.y" valueReference="102" description="External force on the lander (besides gravity), mean over the coming step, world frame" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="contact.force.z" valueReference="103" description="External force on the lander (besides gravity), mean over the coming step, world frame" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="contact.torque.x" valueReference="104" description="External torque about the centre of mass, mean over the coming step, world frame" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="contact.torque.y" valueReference="105" description="External torque about the centre of mass, mean over the coming step, world frame" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="contact.torque.z" valueReference="106" description="External torque about the centre of mass, mean over the coming step, world frame" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="mass" valueReference="301" description="Mass (must be positive)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="0.0" start="77.57018897752576"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="inertia.xx" valueReference="302" description="Principal moment of inertia about the body x axis (positive; the three obey the triangle inequality)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="0.45249276903556696"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="inertia.yy" valueReference="303" description="Principal moment of inertia about the body y axis" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="0.45249276903556696"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="inertia.zz" valueReference="304" description="Principal moment of inertia about the body z axis" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.0" start="0.3878509448876289"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="start.pos.x" valueReference="305" description="Initial position of the centre of mass, world frame" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="start.pos.y" valueReference="306" description="Initial position of the centre of mass, world frame" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="start.pos.z" valueReference="307" description="Initial position of the centre of mass, world frame (Touchdown's start: the lander's lowest point 0.5 mm above the bed)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.0105"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="start.rot.w" valueReference="308" description="Initial orientation, lander to world: quaternion (normalized at initialization; its length must be 1 within 1e-3)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="start.rot.x" valueReference="309" description="Initial orientation, vector part" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="start.rot.y" valueReference="310" description="Initial orientation, vector part" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="start.rot.z" valueReference="311" description="Initial orientation, vector part" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="start.vel.x" valueReference="312" description="Initial velocity, world frame" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="start.vel.y" valueReference="313" description="Initial velocity, world frame" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="start.vel.z" valueReference="314" description="Initial velocity, world frame (the study's 3.6 m/s touchdown)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" start="-3.6"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="start.omega.x" valueReference="315" description="Initial angular velocity, world frame" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="start.omega.y" valueReference="316" description="Initial angular velocity, world frame" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="start.omega.z" valueReference="317" description="Initial angular velocity, world frame" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="gravity" valueReference="318" description="Gravity, pointing down the world z axis (Touchdown's parameter of the same name)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" start="1.62"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="1"/>
      <Unknown index="2"/>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
