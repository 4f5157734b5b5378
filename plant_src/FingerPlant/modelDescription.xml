<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="FingerPlant"
  guid="{8b7a6710-7d1b-4f52-b3a7-42a884a55417}"
  description="2-link planar finger against a time-varying wall (fatcosim plant)"
  author="fatcosim authors"
  copyright="Copyright (c) fatcosim authors"
  license="MIT (licenses/license.txt)"
  generationTool="fatcosim"
  variableNamingConvention="structured"
  numberOfEventIndicators="1">

  <ModelExchange
    modelIdentifier="FingerPlant"
    completedIntegratorStepNotNeeded="false"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="false">
    <SourceFiles>
      <File name="model.c"/>
      <File name="fmu_common.c"/>
      <File name="fmi2_glue.c"/>
      <File name="fmu_core.c"/>
    </SourceFiles>
  </ModelExchange>

  <CoSimulation
    modelIdentifier="FingerPlant"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="false">
    <SourceFiles>
      <File name="model.c"/>
      <File name="fmu_common.c"/>
      <File name="fmi2_glue.c"/>
      <File name="fmu_core.c"/>
    </SourceFiles>
  </CoSimulation>

  <UnitDefinitions>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="rad/s2"><BaseUnit rad="1" s="-2"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/></Unit>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="N.m.s/rad"><BaseUnit kg="1" m="2" s="-1" rad="-1"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="Hz"><BaseUnit s="-1"/></Unit>
    <Unit name="Hz/s"><BaseUnit s="-2"/></Unit>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Initialization and contact begin/end"/>
    <Category name="logStatusError" description="Errors (on unless switched off)"/>
    <Category name="logAll" description="Every FMI call"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="0.6" stepSize="0.001"/>

  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="tau1" valueReference="1" causality="input" variability="continuous" description="joint 1 torque">
      <Real unit="N.m" start="0"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="tau2" valueReference="2" causality="input" variability="continuous" description="joint 2 torque">
      <Real unit="N.m" start="0"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="q1" valueReference="10" causality="output" variability="continuous" description="joint 1 angle from +x">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="q2" valueReference="11" causality="output" variability="continuous" description="joint 2 angle, relative (flexed: q2 &lt; 0)">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="dq1" valueReference="12" causality="output" variability="continuous" description="joint 1 velocity">
      <Real unit="rad/s" derivative="3"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="dq2" valueReference="13" causality="output" variability="continuous" description="joint 2 velocity">
      <Real unit="rad/s" derivative="4"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="x" valueReference="14" causality="output" variability="continuous" description="fingertip x (wall normal)">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="y" valueReference="15" causality="output" variability="continuous" description="fingertip y (along the wall)">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="vx" valueReference="16" causality="output" variability="continuous" description="fingertip velocity x">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="vy" valueReference="17" causality="output" variability="continuous" description="fingertip velocity y">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="f_e" valueReference="18" causality="output" variability="continuous" description="contact force the finger exerts on the wall, >= 0">
      <Real unit="N" min="0"/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="x_e" valueReference="19" causality="output" variability="continuous" description="true wall location (for plots only)">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="k_e" valueReference="20" causality="output" variability="continuous" description="true wall stiffness (for plots only)">
      <Real unit="N/m" min="0"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="l1" valueReference="30" causality="parameter" variability="fixed" description="link 1 length">
      <Real unit="m" start="0.045" min="0"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="l2" valueReference="31" causality="parameter" variability="fixed" description="link 2 length">
      <Real unit="m" start="0.035" min="0"/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="m1" valueReference="32" causality="parameter" variability="fixed" description="link 1 mass">
      <Real unit="kg" start="0.04" min="0"/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="m2" valueReference="33" causality="parameter" variability="fixed" description="link 2 mass">
      <Real unit="kg" start="0.025" min="0"/>
    </ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="lc1" valueReference="34" causality="parameter" variability="fixed" description="joint 1 to centre of mass of link 1">
      <Real unit="m" start="0.0225" min="0"/>
    </ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="lc2" valueReference="35" causality="parameter" variability="fixed" description="joint 2 to centre of mass of link 2">
      <Real unit="m" start="0.0175" min="0"/>
    </ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="I1" valueReference="36" causality="parameter" variability="fixed" description="link 1 inertia about its centre of mass">
      <Real unit="kg.m2" start="6.75e-06" min="0"/>
    </ScalarVariable>
    <!-- 21 -->
    <ScalarVariable name="I2" valueReference="37" causality="parameter" variability="fixed" description="link 2 inertia about its centre of mass">
      <Real unit="kg.m2" start="2.552083333333334e-06" min="0"/>
    </ScalarVariable>
    <!-- 22 -->
    <ScalarVariable name="g" valueReference="38" causality="parameter" variability="fixed" description="gravity along -y">
      <Real unit="m/s2" start="9.81"/>
    </ScalarVariable>
    <!-- 23 -->
    <ScalarVariable name="b1" valueReference="39" causality="parameter" variability="fixed" description="joint 1 viscous friction">
      <Real unit="N.m.s/rad" start="0" min="0"/>
    </ScalarVariable>
    <!-- 24 -->
    <ScalarVariable name="b2" valueReference="40" causality="parameter" variability="fixed" description="joint 2 viscous friction">
      <Real unit="N.m.s/rad" start="0" min="0"/>
    </ScalarVariable>
    <!-- 25 -->
    <ScalarVariable name="Jm1" valueReference="41" causality="parameter" variability="fixed" description="reflected actuator inertia, joint 1">
      <Real unit="kg.m2" start="0" min="0"/>
    </ScalarVariable>
    <!-- 26 -->
    <ScalarVariable name="Jm2" valueReference="42" causality="parameter" variability="fixed" description="reflected actuator inertia, joint 2">
      <Real unit="kg.m2" start="0" min="0"/>
    </ScalarVariable>
    <!-- 27 -->
    <ScalarVariable name="d_e" valueReference="43" causality="parameter" variability="fixed" description="contact damping (never pulls)">
      <Real unit="N.s/m" start="0" min="0"/>
    </ScalarVariable>
    <!-- 28 -->
    <ScalarVariable name="h_int" valueReference="44" causality="parameter" variability="fixed" description="internal RK4 step">
      <Real unit="s" start="0.0001" min="1e-12"/>
    </ScalarVariable>
    <!-- 29 -->
    <ScalarVariable name="x0" valueReference="45" causality="parameter" variability="fixed" description="initial tip x (use_tip_start)">
      <Real unit="m" start="0.034"/>
    </ScalarVariable>
    <!-- 30 -->
    <ScalarVariable name="y0" valueReference="46" causality="parameter" variability="fixed" description="initial tip y (use_tip_start)">
      <Real unit="m" start="0.025"/>
    </ScalarVariable>
    <!-- 31 -->
    <ScalarVariable name="q1_0" valueReference="47" causality="parameter" variability="fixed" description="initial q1 (use_tip_start = false)">
      <Real unit="rad" start="1.4576867847271482"/>
    </ScalarVariable>
    <!-- 32 -->
    <ScalarVariable name="q2_0" valueReference="48" causality="parameter" variability="fixed" description="initial q2 (use_tip_start = false)">
      <Real unit="rad" start="-2.0559555409901957"/>
    </ScalarVariable>
    <!-- 33 -->
    <ScalarVariable name="xe_offset" valueReference="50" causality="parameter" variability="fixed" description="offset of the wall location x_e profile">
      <Real unit="m" start="0.0375"/>
    </ScalarVariable>
    <!-- 34 -->
    <ScalarVariable name="xe_amplitude" valueReference="51" causality="parameter" variability="fixed" description="sinusoid amplitude of the wall location x_e profile">
      <Real unit="m" start="0.004"/>
    </ScalarVariable>
    <!-- 35 -->
    <ScalarVariable name="xe_period" valueReference="52" causality="parameter" variability="fixed" description="sinusoid period of the wall location x_e profile (> 0)">
      <Real unit="s" start="0.6666666666666666" min="0"/>
    </ScalarVariable>
    <!-- 36 -->
    <ScalarVariable name="xe_phase" valueReference="53" causality="parameter" variability="fixed" description="sinusoid time shift of the wall location x_e profile">
      <Real unit="s" start="0.0833"/>
    </ScalarVariable>
    <!-- 37 -->
    <ScalarVariable name="ke_offset" valueReference="54" causality="parameter" variability="fixed" description="offset of the wall stiffness k_e profile">
      <Real unit="N/m" start="40000"/>
    </ScalarVariable>
    <!-- 38 -->
    <ScalarVariable name="ke_amplitude" valueReference="55" causality="parameter" variability="fixed" description="sinusoid amplitude of the wall stiffness k_e profile">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 39 -->
    <ScalarVariable name="ke_period" valueReference="56" causality="parameter" variability="fixed" description="sinusoid period of the wall stiffness k_e profile (> 0)">
      <Real unit="s" start="1" min="0"/>
    </ScalarVariable>
    <!-- 40 -->
    <ScalarVariable name="ke_phase" valueReference="57" causality="parameter" variability="fixed" description="sinusoid time shift of the wall stiffness k_e profile">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 41 -->
    <ScalarVariable name="xe_n" valueReference="60" causality="parameter" variability="fixed" description="number of x_e table rows, 0..16 (0: the table is 0, or xe_table_file's)">
      <Integer start="0" min="0" max="16"/>
    </ScalarVariable>
    <!-- 42 -->
    <ScalarVariable name="ke_n" valueReference="61" causality="parameter" variability="fixed" description="number of k_e table rows, 0..16 (0: the table is 0, or ke_table_file's)">
      <Integer start="0" min="0" max="16"/>
    </ScalarVariable>
    <!-- 43 -->
    <ScalarVariable name="use_tip_start" valueReference="62" causality="parameter" variability="fixed" description="start from (x0, y0) by inverse kinematics, else from (q1_0, q2_0)">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- 44 -->
    <ScalarVariable name="xe_t[1]" valueReference="100" causality="parameter" variability="fixed" description="wall location x_e table: time of row 1">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 45 -->
    <ScalarVariable name="xe_t[2]" valueReference="101" causality="parameter" variability="fixed" description="wall location x_e table: time of row 2">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 46 -->
    <ScalarVariable name="xe_t[3]" valueReference="102" causality="parameter" variability="fixed" description="wall location x_e table: time of row 3">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 47 -->
    <ScalarVariable name="xe_t[4]" valueReference="103" causality="parameter" variability="fixed" description="wall location x_e table: time of row 4">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 48 -->
    <ScalarVariable name="xe_t[5]" valueReference="104" causality="parameter" variability="fixed" description="wall location x_e table: time of row 5">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 49 -->
    <ScalarVariable name="xe_t[6]" valueReference="105" causality="parameter" variability="fixed" description="wall location x_e table: time of row 6">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 50 -->
    <ScalarVariable name="xe_t[7]" valueReference="106" causality="parameter" variability="fixed" description="wall location x_e table: time of row 7">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 51 -->
    <ScalarVariable name="xe_t[8]" valueReference="107" causality="parameter" variability="fixed" description="wall location x_e table: time of row 8">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 52 -->
    <ScalarVariable name="xe_t[9]" valueReference="108" causality="parameter" variability="fixed" description="wall location x_e table: time of row 9">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 53 -->
    <ScalarVariable name="xe_t[10]" valueReference="109" causality="parameter" variability="fixed" description="wall location x_e table: time of row 10">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 54 -->
    <ScalarVariable name="xe_t[11]" valueReference="110" causality="parameter" variability="fixed" description="wall location x_e table: time of row 11">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 55 -->
    <ScalarVariable name="xe_t[12]" valueReference="111" causality="parameter" variability="fixed" description="wall location x_e table: time of row 12">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 56 -->
    <ScalarVariable name="xe_t[13]" valueReference="112" causality="parameter" variability="fixed" description="wall location x_e table: time of row 13">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 57 -->
    <ScalarVariable name="xe_t[14]" valueReference="113" causality="parameter" variability="fixed" description="wall location x_e table: time of row 14">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 58 -->
    <ScalarVariable name="xe_t[15]" valueReference="114" causality="parameter" variability="fixed" description="wall location x_e table: time of row 15">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 59 -->
    <ScalarVariable name="xe_t[16]" valueReference="115" causality="parameter" variability="fixed" description="wall location x_e table: time of row 16">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 60 -->
    <ScalarVariable name="xe_v[1]" valueReference="116" causality="parameter" variability="fixed" description="wall location x_e table: value of row 1">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 61 -->
    <ScalarVariable name="xe_v[2]" valueReference="117" causality="parameter" variability="fixed" description="wall location x_e table: value of row 2">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 62 -->
    <ScalarVariable name="xe_v[3]" valueReference="118" causality="parameter" variability="fixed" description="wall location x_e table: value of row 3">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 63 -->
    <ScalarVariable name="xe_v[4]" valueReference="119" causality="parameter" variability="fixed" description="wall location x_e table: value of row 4">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 64 -->
    <ScalarVariable name="xe_v[5]" valueReference="120" causality="parameter" variability="fixed" description="wall location x_e table: value of row 5">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 65 -->
    <ScalarVariable name="xe_v[6]" valueReference="121" causality="parameter" variability="fixed" description="wall location x_e table: value of row 6">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 66 -->
    <ScalarVariable name="xe_v[7]" valueReference="122" causality="parameter" variability="fixed" description="wall location x_e table: value of row 7">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 67 -->
    <ScalarVariable name="xe_v[8]" valueReference="123" causality="parameter" variability="fixed" description="wall location x_e table: value of row 8">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 68 -->
    <ScalarVariable name="xe_v[9]" valueReference="124" causality="parameter" variability="fixed" description="wall location x_e table: value of row 9">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 69 -->
    <ScalarVariable name="xe_v[10]" valueReference="125" causality="parameter" variability="fixed" description="wall location x_e table: value of row 10">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 70 -->
    <ScalarVariable name="xe_v[11]" valueReference="126" causality="parameter" variability="fixed" description="wall location x_e table: value of row 11">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 71 -->
    <ScalarVariable name="xe_v[12]" valueReference="127" causality="parameter" variability="fixed" description="wall location x_e table: value of row 12">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 72 -->
    <ScalarVariable name="xe_v[13]" valueReference="128" causality="parameter" variability="fixed" description="wall location x_e table: value of row 13">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 73 -->
    <ScalarVariable name="xe_v[14]" valueReference="129" causality="parameter" variability="fixed" description="wall location x_e table: value of row 14">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 74 -->
    <ScalarVariable name="xe_v[15]" valueReference="130" causality="parameter" variability="fixed" description="wall location x_e table: value of row 15">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 75 -->
    <ScalarVariable name="xe_v[16]" valueReference="131" causality="parameter" variability="fixed" description="wall location x_e table: value of row 16">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 76 -->
    <ScalarVariable name="ke_t[1]" valueReference="132" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 1">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 77 -->
    <ScalarVariable name="ke_t[2]" valueReference="133" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 2">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 78 -->
    <ScalarVariable name="ke_t[3]" valueReference="134" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 3">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 79 -->
    <ScalarVariable name="ke_t[4]" valueReference="135" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 4">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 80 -->
    <ScalarVariable name="ke_t[5]" valueReference="136" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 5">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 81 -->
    <ScalarVariable name="ke_t[6]" valueReference="137" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 6">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 82 -->
    <ScalarVariable name="ke_t[7]" valueReference="138" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 7">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 83 -->
    <ScalarVariable name="ke_t[8]" valueReference="139" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 8">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 84 -->
    <ScalarVariable name="ke_t[9]" valueReference="140" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 9">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 85 -->
    <ScalarVariable name="ke_t[10]" valueReference="141" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 10">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 86 -->
    <ScalarVariable name="ke_t[11]" valueReference="142" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 11">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 87 -->
    <ScalarVariable name="ke_t[12]" valueReference="143" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 12">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 88 -->
    <ScalarVariable name="ke_t[13]" valueReference="144" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 13">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 89 -->
    <ScalarVariable name="ke_t[14]" valueReference="145" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 14">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 90 -->
    <ScalarVariable name="ke_t[15]" valueReference="146" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 15">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 91 -->
    <ScalarVariable name="ke_t[16]" valueReference="147" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 16">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 92 -->
    <ScalarVariable name="ke_v[1]" valueReference="148" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 1">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 93 -->
    <ScalarVariable name="ke_v[2]" valueReference="149" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 2">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 94 -->
    <ScalarVariable name="ke_v[3]" valueReference="150" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 3">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 95 -->
    <ScalarVariable name="ke_v[4]" valueReference="151" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 4">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 96 -->
    <ScalarVariable name="ke_v[5]" valueReference="152" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 5">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 97 -->
    <ScalarVariable name="ke_v[6]" valueReference="153" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 6">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 98 -->
    <ScalarVariable name="ke_v[7]" valueReference="154" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 7">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 99 -->
    <ScalarVariable name="ke_v[8]" valueReference="155" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 8">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 100 -->
    <ScalarVariable name="ke_v[9]" valueReference="156" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 9">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 101 -->
    <ScalarVariable name="ke_v[10]" valueReference="157" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 10">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 102 -->
    <ScalarVariable name="ke_v[11]" valueReference="158" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 11">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 103 -->
    <ScalarVariable name="ke_v[12]" valueReference="159" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 12">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 104 -->
    <ScalarVariable name="ke_v[13]" valueReference="160" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 13">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 105 -->
    <ScalarVariable name="ke_v[14]" valueReference="161" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 14">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 106 -->
    <ScalarVariable name="ke_v[15]" valueReference="162" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 15">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 107 -->
    <ScalarVariable name="ke_v[16]" valueReference="163" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 16">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 108 -->
    <ScalarVariable name="der(dq1)" valueReference="21" causality="local" variability="continuous" description="joint 1 acceleration (Model Exchange state derivative)">
      <Real unit="rad/s2" derivative="5"/>
    </ScalarVariable>
    <!-- 109 -->
    <ScalarVariable name="der(dq2)" valueReference="22" causality="local" variability="continuous" description="joint 2 acceleration (Model Exchange state derivative)">
      <Real unit="rad/s2" derivative="6"/>
    </ScalarVariable>
    <!-- 110 -->
    <ScalarVariable name="xe_table_file" valueReference="70" causality="parameter" variability="fixed" description="wall location x_e table file (2 columns t, v or 5 columns t, a0..a3; empty: the xe_t, xe_v rows), read at initialization">
      <String start=""/>
    </ScalarVariable>
    <!-- 111 -->
    <ScalarVariable name="ke_table_file" valueReference="71" causality="parameter" variability="fixed" description="wall stiffness k_e table file (2 columns t, v or 5 columns t, a0..a3; empty: the ke_t, ke_v rows), read at initialization">
      <String start=""/>
    </ScalarVariable>
    <!-- 112 -->
    <ScalarVariable name="xe_sines_n" valueReference="72" causality="parameter" variability="fixed" description="number of extra sinusoids of the wall location x_e profile, 0..16">
      <Integer start="0" min="0" max="16"/>
    </ScalarVariable>
    <!-- 113 -->
    <ScalarVariable name="ke_sines_n" valueReference="73" causality="parameter" variability="fixed" description="number of extra sinusoids of the wall stiffness k_e profile, 0..16">
      <Integer start="0" min="0" max="16"/>
    </ScalarVariable>
    <!-- 114 -->
    <ScalarVariable name="xe_chirp_amplitude" valueReference="80" causality="parameter" variability="fixed" description="chirp amplitude of the wall location x_e profile (0: no chirp)">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 115 -->
    <ScalarVariable name="xe_chirp_f0" valueReference="81" causality="parameter" variability="fixed" description="chirp start frequency of the wall location x_e profile">
      <Real unit="Hz" start="0"/>
    </ScalarVariable>
    <!-- 116 -->
    <ScalarVariable name="xe_chirp_rate" valueReference="82" causality="parameter" variability="fixed" description="chirp frequency rate of the wall location x_e profile">
      <Real unit="Hz/s" start="0"/>
    </ScalarVariable>
    <!-- 117 -->
    <ScalarVariable name="xe_chirp_t0" valueReference="83" causality="parameter" variability="fixed" description="chirp start time of the wall location x_e profile (zero before)">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 118 -->
    <ScalarVariable name="ke_chirp_amplitude" valueReference="84" causality="parameter" variability="fixed" description="chirp amplitude of the wall stiffness k_e profile (0: no chirp)">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 119 -->
    <ScalarVariable name="ke_chirp_f0" valueReference="85" causality="parameter" variability="fixed" description="chirp start frequency of the wall stiffness k_e profile">
      <Real unit="Hz" start="0"/>
    </ScalarVariable>
    <!-- 120 -->
    <ScalarVariable name="ke_chirp_rate" valueReference="86" causality="parameter" variability="fixed" description="chirp frequency rate of the wall stiffness k_e profile">
      <Real unit="Hz/s" start="0"/>
    </ScalarVariable>
    <!-- 121 -->
    <ScalarVariable name="ke_chirp_t0" valueReference="87" causality="parameter" variability="fixed" description="chirp start time of the wall stiffness k_e profile (zero before)">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 122 -->
    <ScalarVariable name="xe_sine_amplitude[1]" valueReference="200" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 1">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 123 -->
    <ScalarVariable name="xe_sine_amplitude[2]" valueReference="201" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 2">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 124 -->
    <ScalarVariable name="xe_sine_amplitude[3]" valueReference="202" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 3">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 125 -->
    <ScalarVariable name="xe_sine_amplitude[4]" valueReference="203" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 4">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 126 -->
    <ScalarVariable name="xe_sine_amplitude[5]" valueReference="204" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 5">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 127 -->
    <ScalarVariable name="xe_sine_amplitude[6]" valueReference="205" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 6">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 128 -->
    <ScalarVariable name="xe_sine_amplitude[7]" valueReference="206" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 7">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 129 -->
    <ScalarVariable name="xe_sine_amplitude[8]" valueReference="207" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 8">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 130 -->
    <ScalarVariable name="xe_sine_amplitude[9]" valueReference="208" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 9">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 131 -->
    <ScalarVariable name="xe_sine_amplitude[10]" valueReference="209" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 10">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 132 -->
    <ScalarVariable name="xe_sine_amplitude[11]" valueReference="210" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 11">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 133 -->
    <ScalarVariable name="xe_sine_amplitude[12]" valueReference="211" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 12">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 134 -->
    <ScalarVariable name="xe_sine_amplitude[13]" valueReference="212" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 13">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 135 -->
    <ScalarVariable name="xe_sine_amplitude[14]" valueReference="213" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 14">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 136 -->
    <ScalarVariable name="xe_sine_amplitude[15]" valueReference="214" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 15">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 137 -->
    <ScalarVariable name="xe_sine_amplitude[16]" valueReference="215" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 16">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 138 -->
    <ScalarVariable name="xe_sine_period[1]" valueReference="216" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 1">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 139 -->
    <ScalarVariable name="xe_sine_period[2]" valueReference="217" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 2">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 140 -->
    <ScalarVariable name="xe_sine_period[3]" valueReference="218" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 3">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 141 -->
    <ScalarVariable name="xe_sine_period[4]" valueReference="219" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 4">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 142 -->
    <ScalarVariable name="xe_sine_period[5]" valueReference="220" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 5">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 143 -->
    <ScalarVariable name="xe_sine_period[6]" valueReference="221" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 6">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 144 -->
    <ScalarVariable name="xe_sine_period[7]" valueReference="222" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 7">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 145 -->
    <ScalarVariable name="xe_sine_period[8]" valueReference="223" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 8">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 146 -->
    <ScalarVariable name="xe_sine_period[9]" valueReference="224" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 9">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 147 -->
    <ScalarVariable name="xe_sine_period[10]" valueReference="225" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 10">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 148 -->
    <ScalarVariable name="xe_sine_period[11]" valueReference="226" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 11">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 149 -->
    <ScalarVariable name="xe_sine_period[12]" valueReference="227" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 12">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 150 -->
    <ScalarVariable name="xe_sine_period[13]" valueReference="228" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 13">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 151 -->
    <ScalarVariable name="xe_sine_period[14]" valueReference="229" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 14">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 152 -->
    <ScalarVariable name="xe_sine_period[15]" valueReference="230" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 15">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 153 -->
    <ScalarVariable name="xe_sine_period[16]" valueReference="231" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 16">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 154 -->
    <ScalarVariable name="xe_sine_phase[1]" valueReference="232" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 1">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 155 -->
    <ScalarVariable name="xe_sine_phase[2]" valueReference="233" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 2">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 156 -->
    <ScalarVariable name="xe_sine_phase[3]" valueReference="234" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 3">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 157 -->
    <ScalarVariable name="xe_sine_phase[4]" valueReference="235" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 4">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 158 -->
    <ScalarVariable name="xe_sine_phase[5]" valueReference="236" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 5">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 159 -->
    <ScalarVariable name="xe_sine_phase[6]" valueReference="237" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 6">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 160 -->
    <ScalarVariable name="xe_sine_phase[7]" valueReference="238" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 7">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 161 -->
    <ScalarVariable name="xe_sine_phase[8]" valueReference="239" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 8">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 162 -->
    <ScalarVariable name="xe_sine_phase[9]" valueReference="240" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 9">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 163 -->
    <ScalarVariable name="xe_sine_phase[10]" valueReference="241" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 10">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 164 -->
    <ScalarVariable name="xe_sine_phase[11]" valueReference="242" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 11">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 165 -->
    <ScalarVariable name="xe_sine_phase[12]" valueReference="243" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 12">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 166 -->
    <ScalarVariable name="xe_sine_phase[13]" valueReference="244" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 13">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 167 -->
    <ScalarVariable name="xe_sine_phase[14]" valueReference="245" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 14">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 168 -->
    <ScalarVariable name="xe_sine_phase[15]" valueReference="246" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 15">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 169 -->
    <ScalarVariable name="xe_sine_phase[16]" valueReference="247" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 16">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 170 -->
    <ScalarVariable name="ke_sine_amplitude[1]" valueReference="248" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 1">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 171 -->
    <ScalarVariable name="ke_sine_amplitude[2]" valueReference="249" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 2">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 172 -->
    <ScalarVariable name="ke_sine_amplitude[3]" valueReference="250" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 3">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 173 -->
    <ScalarVariable name="ke_sine_amplitude[4]" valueReference="251" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 4">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 174 -->
    <ScalarVariable name="ke_sine_amplitude[5]" valueReference="252" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 5">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 175 -->
    <ScalarVariable name="ke_sine_amplitude[6]" valueReference="253" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 6">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 176 -->
    <ScalarVariable name="ke_sine_amplitude[7]" valueReference="254" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 7">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 177 -->
    <ScalarVariable name="ke_sine_amplitude[8]" valueReference="255" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 8">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 178 -->
    <ScalarVariable name="ke_sine_amplitude[9]" valueReference="256" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 9">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 179 -->
    <ScalarVariable name="ke_sine_amplitude[10]" valueReference="257" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 10">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 180 -->
    <ScalarVariable name="ke_sine_amplitude[11]" valueReference="258" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 11">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 181 -->
    <ScalarVariable name="ke_sine_amplitude[12]" valueReference="259" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 12">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 182 -->
    <ScalarVariable name="ke_sine_amplitude[13]" valueReference="260" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 13">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 183 -->
    <ScalarVariable name="ke_sine_amplitude[14]" valueReference="261" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 14">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 184 -->
    <ScalarVariable name="ke_sine_amplitude[15]" valueReference="262" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 15">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 185 -->
    <ScalarVariable name="ke_sine_amplitude[16]" valueReference="263" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 16">
      <Real unit="N/m" start="0"/>
    </ScalarVariable>
    <!-- 186 -->
    <ScalarVariable name="ke_sine_period[1]" valueReference="264" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 1">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 187 -->
    <ScalarVariable name="ke_sine_period[2]" valueReference="265" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 2">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 188 -->
    <ScalarVariable name="ke_sine_period[3]" valueReference="266" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 3">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 189 -->
    <ScalarVariable name="ke_sine_period[4]" valueReference="267" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 4">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 190 -->
    <ScalarVariable name="ke_sine_period[5]" valueReference="268" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 5">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 191 -->
    <ScalarVariable name="ke_sine_period[6]" valueReference="269" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 6">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 192 -->
    <ScalarVariable name="ke_sine_period[7]" valueReference="270" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 7">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 193 -->
    <ScalarVariable name="ke_sine_period[8]" valueReference="271" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 8">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 194 -->
    <ScalarVariable name="ke_sine_period[9]" valueReference="272" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 9">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 195 -->
    <ScalarVariable name="ke_sine_period[10]" valueReference="273" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 10">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 196 -->
    <ScalarVariable name="ke_sine_period[11]" valueReference="274" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 11">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 197 -->
    <ScalarVariable name="ke_sine_period[12]" valueReference="275" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 12">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 198 -->
    <ScalarVariable name="ke_sine_period[13]" valueReference="276" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 13">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 199 -->
    <ScalarVariable name="ke_sine_period[14]" valueReference="277" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 14">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 200 -->
    <ScalarVariable name="ke_sine_period[15]" valueReference="278" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 15">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 201 -->
    <ScalarVariable name="ke_sine_period[16]" valueReference="279" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 16">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <!-- 202 -->
    <ScalarVariable name="ke_sine_phase[1]" valueReference="280" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 1">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 203 -->
    <ScalarVariable name="ke_sine_phase[2]" valueReference="281" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 2">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 204 -->
    <ScalarVariable name="ke_sine_phase[3]" valueReference="282" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 3">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 205 -->
    <ScalarVariable name="ke_sine_phase[4]" valueReference="283" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 4">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 206 -->
    <ScalarVariable name="ke_sine_phase[5]" valueReference="284" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 5">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 207 -->
    <ScalarVariable name="ke_sine_phase[6]" valueReference="285" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 6">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 208 -->
    <ScalarVariable name="ke_sine_phase[7]" valueReference="286" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 7">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 209 -->
    <ScalarVariable name="ke_sine_phase[8]" valueReference="287" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 8">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 210 -->
    <ScalarVariable name="ke_sine_phase[9]" valueReference="288" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 9">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 211 -->
    <ScalarVariable name="ke_sine_phase[10]" valueReference="289" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 10">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 212 -->
    <ScalarVariable name="ke_sine_phase[11]" valueReference="290" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 11">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 213 -->
    <ScalarVariable name="ke_sine_phase[12]" valueReference="291" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 12">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 214 -->
    <ScalarVariable name="ke_sine_phase[13]" valueReference="292" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 13">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 215 -->
    <ScalarVariable name="ke_sine_phase[14]" valueReference="293" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 14">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 216 -->
    <ScalarVariable name="ke_sine_phase[15]" valueReference="294" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 15">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- 217 -->
    <ScalarVariable name="ke_sine_phase[16]" valueReference="295" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 16">
      <Real unit="s" start="0"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies="3"/>
      <Unknown index="4" dependencies="4"/>
      <Unknown index="5" dependencies="5"/>
      <Unknown index="6" dependencies="6"/>
      <Unknown index="7" dependencies="3 4"/>
      <Unknown index="8" dependencies="3 4"/>
      <Unknown index="9" dependencies="3 4 5 6"/>
      <Unknown index="10" dependencies="3 4 5 6"/>
      <Unknown index="11" dependencies="3 4 5 6"/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="5" dependencies="5"/>
      <Unknown index="6" dependencies="6"/>
      <Unknown index="108" dependencies="1 2 3 4 5 6"/>
      <Unknown index="109" dependencies="1 2 3 4 5 6"/>
    </Derivatives>
    <InitialUnknowns>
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
      <Unknown index="108"/>
      <Unknown index="109"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
