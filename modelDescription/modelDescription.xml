<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Touchdown" guid="{db137999-1bf4-773d-e965-d76888677d3c}" description="DEM contact model of a lunar lander&apos;s crushable honeycomb buffer and footpads on regolith: give it the lander&apos;s pose and twist, it gives back the contact wrench" author="Touchdown contributors" version="0.1.0" license="MIT OR Apache-2.0" generationTool="Touchdown fmu_build" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="touchdown" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="true" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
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
    <Unit name="J">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="deg">
      <BaseUnit rad="1" factor="0.017453292519943295"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Fidelity">
      <Enumeration>
        <Item name="analytic" value="1" description="Calibrated crush and bearing laws, fitted to the coarse DEM"/>
        <Item name="coarse" value="2" description="DEM: bonded particles on a coarse-grained regolith bed"/>
        <Item name="fine" value="3" description="DEM on the study&apos;s graded bed of 90,176 grains (tens of minutes per landing)"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Lifecycle: instantiation, initialization, scene building, reset"/>
    <Category name="logStatusWarning" description="Calls that return fmi2Warning, and the engine&apos;s warnings (a bed still moving, a step above its limit)"/>
    <Category name="logStatusError" description="Calls that return fmi2Error or fmi2Fatal (always logged)"/>
    <Category name="logDem" description="Per communication step: DEM sub-steps, wrench, energy residual"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="0.1" stepSize="0.001"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="lander.pos.x" valueReference="1" description="Position of the lander frame&apos;s origin, world frame" causality="input" variability="continuous">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="lander.pos.y" valueReference="2" description="Position of the lander frame&apos;s origin, world frame" causality="input" variability="continuous">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="lander.pos.z" valueReference="3" description="Position of the lander frame&apos;s origin, world frame (z up)" causality="input" variability="continuous">
      <Real unit="m" start="1.1304"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="lander.rot.w" valueReference="4" description="Orientation: unit quaternion, lander to world, scalar part" causality="input" variability="continuous">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="lander.rot.x" valueReference="5" description="Orientation: unit quaternion, lander to world, vector part" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="lander.rot.y" valueReference="6" description="Orientation: unit quaternion, lander to world, vector part" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="lander.rot.z" valueReference="7" description="Orientation: unit quaternion, lander to world, vector part" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="lander.vel.x" valueReference="8" description="Velocity of the lander frame&apos;s origin, world frame" causality="input" variability="continuous">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="lander.vel.y" valueReference="9" description="Velocity of the lander frame&apos;s origin, world frame" causality="input" variability="continuous">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="lander.vel.z" valueReference="10" description="Velocity of the lander frame&apos;s origin, world frame" causality="input" variability="continuous">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="lander.omega.x" valueReference="11" description="Angular velocity of the lander, world frame" causality="input" variability="continuous">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="lander.omega.y" valueReference="12" description="Angular velocity of the lander, world frame" causality="input" variability="continuous">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="lander.omega.z" valueReference="13" description="Angular velocity of the lander, world frame" causality="input" variability="continuous">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="contact.force.x" valueReference="101" description="Force of buffer and ground on the lander, mean over the last step (impulse / h), world frame" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="contact.force.y" valueReference="102" description="Force of buffer and ground on the lander, mean over the last step (impulse / h), world frame" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="contact.force.z" valueReference="103" description="Force of buffer and ground on the lander, mean over the last step (impulse / h), world frame" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="contact.torque.x" valueReference="104" description="Torque about the lander frame&apos;s origin, mean over the last step, world frame" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="contact.torque.y" valueReference="105" description="Torque about the lander frame&apos;s origin, mean over the last step, world frame" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="contact.torque.z" valueReference="106" description="Torque about the lander frame&apos;s origin, mean over the last step, world frame" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="buffer.stroke" valueReference="107" description="Honeycomb crush, the deepest so far (0 in a scene without a buffer)" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="buffer.energy" valueReference="108" description="Energy absorbed by the buffer (0 in a scene without a buffer)" causality="output" variability="continuous">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="soil.energy" valueReference="109" description="Energy dissipated in the regolith since initialization" causality="output" variability="continuous">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="soil.sinkage" valueReference="110" description="Deepest penetration so far of the lander below the undisturbed surface" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="energy.residual" valueReference="111" description="Energy-ledger residual since initialization (stored + dissipated - work put in)" causality="output" variability="continuous">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="bonds.broken" valueReference="201" description="Bonds broken so far" causality="output" variability="discrete">
      <Integer/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="particles.active" valueReference="202" description="Particles the engine integrates (neither fixed nor asleep)" causality="output" variability="discrete">
      <Integer/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="dem.substeps" valueReference="203" description="DEM steps taken in the last communication step" causality="output" variability="discrete">
      <Integer/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="scene" valueReference="301" description="Scene: a scene file&apos;s path (.toml, see scenes/ in the source) or a built-in scene: study-lander (the study&apos;s 1,200 kg lander on a cobweb buffer over a regolith bed, a quarter-scale Froude model driven at full scale: the inputs, the time and the outputs are the full-size lander&apos;s; default), cobweb-lander (a small cobweb-buffered lander over the same bed, unscaled), cobweb-lander-tiny (the same, small), footpad-regolith (a rigid footpad, no buffer), footpad-regolith-tiny, hex-block (a honeycomb specimen on a rigid floor, the lander as platen), four-leg-lander (four rigid feet on regolith), four-leg-cobweb-lander (the same feet, each with cobweb-lander-tiny&apos;s buffer)" causality="parameter" variability="fixed" initial="exact">
      <String start="study-lander"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="fidelity" valueReference="302" description="Model level of every scene: analytic (calibrated laws), coarse (DEM) or fine (DEM on the study&apos;s graded bed)" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="Fidelity" start="2"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="slope" valueReference="303" description="Terrain slope, tilting the terrain about the world y axis" causality="parameter" variability="fixed" initial="exact">
      <Real unit="deg" min="-30.0" max="30.0" start="0.0"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="gravity" valueReference="304" description="Gravity, pointing down the world z axis (0 only for a scene without a bed: hex-block)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" min="0.0" max="30.0" start="1.62"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="seed" valueReference="305" description="Random seed of the regolith bed" causality="parameter" variability="fixed" initial="exact">
      <Integer min="0" start="1"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="threads" valueReference="306" description="Worker threads of this instance (start 2, so that instances side by side share the cores; 0: all cores); results do not depend on it" causality="parameter" variability="fixed" initial="exact">
      <Integer min="0" max="256" start="2"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="beds" valueReference="307" description="Folder of the bed cache: settled regolith beds the FMU does not ship (another slope, seed, gravity or scene file) are settled once and kept there for every later instance and process. Empty: the environment variable TOUCHDOWN_BEDS, else $XDG_CACHE_HOME/touchdown/beds, else ~/.cache/touchdown/beds (Windows: the local application data folder&apos;s touchdown/beds)" causality="parameter" variability="fixed" initial="exact">
      <String start=""/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="two_rate" valueReference="308" description="Two-rate stepping at the DEM levels: the regolith&apos;s grain-grain and grain-body contacts step this many DEM steps at a time, the buffer at every step (1: off, one step for everything; 0: as long as the grains&apos; own stability limit allows, at most 16; docs: Two-rate stepping). Refused for a scene without loose grains" causality="parameter" variability="fixed" initial="exact">
      <Integer min="0" max="16" start="1"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="14" dependencies=""/>
      <Unknown index="15" dependencies=""/>
      <Unknown index="16" dependencies=""/>
      <Unknown index="17" dependencies=""/>
      <Unknown index="18" dependencies=""/>
      <Unknown index="19" dependencies=""/>
      <Unknown index="20" dependencies=""/>
      <Unknown index="21" dependencies=""/>
      <Unknown index="22" dependencies=""/>
      <Unknown index="23" dependencies=""/>
      <Unknown index="24" dependencies=""/>
      <Unknown index="25" dependencies=""/>
      <Unknown index="26" dependencies=""/>
      <Unknown index="27" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="14"/>
      <Unknown index="15"/>
      <Unknown index="16"/>
      <Unknown index="17"/>
      <Unknown index="18"/>
      <Unknown index="19"/>
      <Unknown index="20"/>
      <Unknown index="21"/>
      <Unknown index="22"/>
      <Unknown index="23"/>
      <Unknown index="24"/>
      <Unknown index="25"/>
      <Unknown index="26"/>
      <Unknown index="27"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
