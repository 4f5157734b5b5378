<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="3.0"
  modelName="FingerPlant"
  instantiationToken="{8b7a6710-7d1b-4f52-b3a7-42a884a55417}"
  description="2-link planar finger against a time-varying wall (fatcosim plant)"
  author="fatcosim authors"
  copyright="Copyright (c) fatcosim authors"
  license="MIT (licenses/license.txt)"
  generationTool="fatcosim"
  variableNamingConvention="structured">

  <CoSimulation
    modelIdentifier="FingerPlant"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true"
    canSerializeFMUState="true"
    providesDirectionalDerivatives="false"
    providesAdjointDerivatives="false"
    hasEventMode="false"
    canReturnEarlyAfterIntermediateUpdate="false"
    providesIntermediateUpdate="false"/>

  <UnitDefinitions>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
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
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" description="simulation time" unit="s"/>
    <Float64 name="tau1" valueReference="1" causality="input" variability="continuous" description="joint 1 torque" unit="N.m" start="0"/>
    <Float64 name="tau2" valueReference="2" causality="input" variability="continuous" description="joint 2 torque" unit="N.m" start="0"/>
    <Float64 name="q1" valueReference="10" causality="output" variability="continuous" description="joint 1 angle from +x" unit="rad"/>
    <Float64 name="q2" valueReference="11" causality="output" variability="continuous" description="joint 2 angle, relative (flexed: q2 &lt; 0)" unit="rad"/>
    <Float64 name="dq1" valueReference="12" causality="output" variability="continuous" description="joint 1 velocity" unit="rad/s"/>
    <Float64 name="dq2" valueReference="13" causality="output" variability="continuous" description="joint 2 velocity" unit="rad/s"/>
    <Float64 name="x" valueReference="14" causality="output" variability="continuous" description="fingertip x (wall normal)" unit="m"/>
    <Float64 name="y" valueReference="15" causality="output" variability="continuous" description="fingertip y (along the wall)" unit="m"/>
    <Float64 name="vx" valueReference="16" causality="output" variability="continuous" description="fingertip velocity x" unit="m/s"/>
    <Float64 name="vy" valueReference="17" causality="output" variability="continuous" description="fingertip velocity y" unit="m/s"/>
    <Float64 name="f_e" valueReference="18" causality="output" variability="continuous" description="contact force the finger exerts on the wall, &gt;= 0" unit="N" min="0"/>
    <Float64 name="x_e" valueReference="19" causality="output" variability="continuous" description="true wall location (for plots only)" unit="m"/>
    <Float64 name="k_e" valueReference="20" causality="output" variability="continuous" description="true wall stiffness (for plots only)" unit="N/m" min="0"/>
    <Float64 name="l1" valueReference="30" causality="parameter" variability="fixed" description="link 1 length" unit="m" start="0.045" min="0"/>
    <Float64 name="l2" valueReference="31" causality="parameter" variability="fixed" description="link 2 length" unit="m" start="0.035" min="0"/>
    <Float64 name="m1" valueReference="32" causality="parameter" variability="fixed" description="link 1 mass" unit="kg" start="0.04" min="0"/>
    <Float64 name="m2" valueReference="33" causality="parameter" variability="fixed" description="link 2 mass" unit="kg" start="0.025" min="0"/>
    <Float64 name="lc1" valueReference="34" causality="parameter" variability="fixed" description="joint 1 to centre of mass of link 1" unit="m" start="0.0225" min="0"/>
    <Float64 name="lc2" valueReference="35" causality="parameter" variability="fixed" description="joint 2 to centre of mass of link 2" unit="m" start="0.0175" min="0"/>
    <Float64 name="I1" valueReference="36" causality="parameter" variability="fixed" description="link 1 inertia about its centre of mass" unit="kg.m2" start="6.75e-06" min="0"/>
    <Float64 name="I2" valueReference="37" causality="parameter" variability="fixed" description="link 2 inertia about its centre of mass" unit="kg.m2" start="2.552083333333334e-06" min="0"/>
    <Float64 name="g" valueReference="38" causality="parameter" variability="fixed" description="gravity along -y" unit="m/s2" start="9.81"/>
    <Float64 name="b1" valueReference="39" causality="parameter" variability="fixed" description="joint 1 viscous friction" unit="N.m.s/rad" start="0" min="0"/>
    <Float64 name="b2" valueReference="40" causality="parameter" variability="fixed" description="joint 2 viscous friction" unit="N.m.s/rad" start="0" min="0"/>
    <Float64 name="Jm1" valueReference="41" causality="parameter" variability="fixed" description="reflected actuator inertia, joint 1" unit="kg.m2" start="0" min="0"/>
    <Float64 name="Jm2" valueReference="42" causality="parameter" variability="fixed" description="reflected actuator inertia, joint 2" unit="kg.m2" start="0" min="0"/>
    <Float64 name="d_e" valueReference="43" causality="parameter" variability="fixed" description="contact damping (never pulls)" unit="N.s/m" start="0" min="0"/>
    <Float64 name="h_int" valueReference="44" causality="parameter" variability="fixed" description="internal RK4 step" unit="s" start="0.0001" min="1e-12"/>
    <Float64 name="x0" valueReference="45" causality="parameter" variability="fixed" description="initial tip x (use_tip_start)" unit="m" start="0.034"/>
    <Float64 name="y0" valueReference="46" causality="parameter" variability="fixed" description="initial tip y (use_tip_start)" unit="m" start="0.025"/>
    <Float64 name="q1_0" valueReference="47" causality="parameter" variability="fixed" description="initial q1 (use_tip_start = false)" unit="rad" start="1.4576867847271482"/>
    <Float64 name="q2_0" valueReference="48" causality="parameter" variability="fixed" description="initial q2 (use_tip_start = false)" unit="rad" start="-2.0559555409901957"/>
    <Float64 name="xe_offset" valueReference="50" causality="parameter" variability="fixed" description="offset of the wall location x_e profile" unit="m" start="0.0375"/>
    <Float64 name="xe_amplitude" valueReference="51" causality="parameter" variability="fixed" description="sinusoid amplitude of the wall location x_e profile" unit="m" start="0.004"/>
    <Float64 name="xe_period" valueReference="52" causality="parameter" variability="fixed" description="sinusoid period of the wall location x_e profile (&gt; 0)" unit="s" start="0.6666666666666666" min="0"/>
    <Float64 name="xe_phase" valueReference="53" causality="parameter" variability="fixed" description="sinusoid time shift of the wall location x_e profile" unit="s" start="0.0833"/>
    <Float64 name="ke_offset" valueReference="54" causality="parameter" variability="fixed" description="offset of the wall stiffness k_e profile" unit="N/m" start="40000"/>
    <Float64 name="ke_amplitude" valueReference="55" causality="parameter" variability="fixed" description="sinusoid amplitude of the wall stiffness k_e profile" unit="N/m" start="0"/>
    <Float64 name="ke_period" valueReference="56" causality="parameter" variability="fixed" description="sinusoid period of the wall stiffness k_e profile (&gt; 0)" unit="s" start="1" min="0"/>
    <Float64 name="ke_phase" valueReference="57" causality="parameter" variability="fixed" description="sinusoid time shift of the wall stiffness k_e profile" unit="s" start="0"/>
    <Int32 name="xe_n" valueReference="60" causality="parameter" variability="fixed" description="number of x_e table rows, 0..16 (0: the table is 0, or xe_table_file's)" start="0" min="0" max="16"/>
    <Int32 name="ke_n" valueReference="61" causality="parameter" variability="fixed" description="number of k_e table rows, 0..16 (0: the table is 0, or ke_table_file's)" start="0" min="0" max="16"/>
    <Boolean name="use_tip_start" valueReference="62" causality="parameter" variability="fixed" description="start from (x0, y0) by inverse kinematics, else from (q1_0, q2_0)" start="true"/>
    <Float64 name="xe_t[1]" valueReference="100" causality="parameter" variability="fixed" description="wall location x_e table: time of row 1" unit="s" start="0"/>
    <Float64 name="xe_t[2]" valueReference="101" causality="parameter" variability="fixed" description="wall location x_e table: time of row 2" unit="s" start="0"/>
    <Float64 name="xe_t[3]" valueReference="102" causality="parameter" variability="fixed" description="wall location x_e table: time of row 3" unit="s" start="0"/>
    <Float64 name="xe_t[4]" valueReference="103" causality="parameter" variability="fixed" description="wall location x_e table: time of row 4" unit="s" start="0"/>
    <Float64 name="xe_t[5]" valueReference="104" causality="parameter" variability="fixed" description="wall location x_e table: time of row 5" unit="s" start="0"/>
    <Float64 name="xe_t[6]" valueReference="105" causality="parameter" variability="fixed" description="wall location x_e table: time of row 6" unit="s" start="0"/>
    <Float64 name="xe_t[7]" valueReference="106" causality="parameter" variability="fixed" description="wall location x_e table: time of row 7" unit="s" start="0"/>
    <Float64 name="xe_t[8]" valueReference="107" causality="parameter" variability="fixed" description="wall location x_e table: time of row 8" unit="s" start="0"/>
    <Float64 name="xe_t[9]" valueReference="108" causality="parameter" variability="fixed" description="wall location x_e table: time of row 9" unit="s" start="0"/>
    <Float64 name="xe_t[10]" valueReference="109" causality="parameter" variability="fixed" description="wall location x_e table: time of row 10" unit="s" start="0"/>
    <Float64 name="xe_t[11]" valueReference="110" causality="parameter" variability="fixed" description="wall location x_e table: time of row 11" unit="s" start="0"/>
    <Float64 name="xe_t[12]" valueReference="111" causality="parameter" variability="fixed" description="wall location x_e table: time of row 12" unit="s" start="0"/>
    <Float64 name="xe_t[13]" valueReference="112" causality="parameter" variability="fixed" description="wall location x_e table: time of row 13" unit="s" start="0"/>
    <Float64 name="xe_t[14]" valueReference="113" causality="parameter" variability="fixed" description="wall location x_e table: time of row 14" unit="s" start="0"/>
    <Float64 name="xe_t[15]" valueReference="114" causality="parameter" variability="fixed" description="wall location x_e table: time of row 15" unit="s" start="0"/>
    <Float64 name="xe_t[16]" valueReference="115" causality="parameter" variability="fixed" description="wall location x_e table: time of row 16" unit="s" start="0"/>
    <Float64 name="xe_v[1]" valueReference="116" causality="parameter" variability="fixed" description="wall location x_e table: value of row 1" unit="m" start="0"/>
    <Float64 name="xe_v[2]" valueReference="117" causality="parameter" variability="fixed" description="wall location x_e table: value of row 2" unit="m" start="0"/>
    <Float64 name="xe_v[3]" valueReference="118" causality="parameter" variability="fixed" description="wall location x_e table: value of row 3" unit="m" start="0"/>
    <Float64 name="xe_v[4]" valueReference="119" causality="parameter" variability="fixed" description="wall location x_e table: value of row 4" unit="m" start="0"/>
    <Float64 name="xe_v[5]" valueReference="120" causality="parameter" variability="fixed" description="wall location x_e table: value of row 5" unit="m" start="0"/>
    <Float64 name="xe_v[6]" valueReference="121" causality="parameter" variability="fixed" description="wall location x_e table: value of row 6" unit="m" start="0"/>
    <Float64 name="xe_v[7]" valueReference="122" causality="parameter" variability="fixed" description="wall location x_e table: value of row 7" unit="m" start="0"/>
    <Float64 name="xe_v[8]" valueReference="123" causality="parameter" variability="fixed" description="wall location x_e table: value of row 8" unit="m" start="0"/>
    <Float64 name="xe_v[9]" valueReference="124" causality="parameter" variability="fixed" description="wall location x_e table: value of row 9" unit="m" start="0"/>
    <Float64 name="xe_v[10]" valueReference="125" causality="parameter" variability="fixed" description="wall location x_e table: value of row 10" unit="m" start="0"/>
    <Float64 name="xe_v[11]" valueReference="126" causality="parameter" variability="fixed" description="wall location x_e table: value of row 11" unit="m" start="0"/>
    <Float64 name="xe_v[12]" valueReference="127" causality="parameter" variability="fixed" description="wall location x_e table: value of row 12" unit="m" start="0"/>
    <Float64 name="xe_v[13]" valueReference="128" causality="parameter" variability="fixed" description="wall location x_e table: value of row 13" unit="m" start="0"/>
    <Float64 name="xe_v[14]" valueReference="129" causality="parameter" variability="fixed" description="wall location x_e table: value of row 14" unit="m" start="0"/>
    <Float64 name="xe_v[15]" valueReference="130" causality="parameter" variability="fixed" description="wall location x_e table: value of row 15" unit="m" start="0"/>
    <Float64 name="xe_v[16]" valueReference="131" causality="parameter" variability="fixed" description="wall location x_e table: value of row 16" unit="m" start="0"/>
    <Float64 name="ke_t[1]" valueReference="132" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 1" unit="s" start="0"/>
    <Float64 name="ke_t[2]" valueReference="133" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 2" unit="s" start="0"/>
    <Float64 name="ke_t[3]" valueReference="134" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 3" unit="s" start="0"/>
    <Float64 name="ke_t[4]" valueReference="135" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 4" unit="s" start="0"/>
    <Float64 name="ke_t[5]" valueReference="136" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 5" unit="s" start="0"/>
    <Float64 name="ke_t[6]" valueReference="137" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 6" unit="s" start="0"/>
    <Float64 name="ke_t[7]" valueReference="138" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 7" unit="s" start="0"/>
    <Float64 name="ke_t[8]" valueReference="139" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 8" unit="s" start="0"/>
    <Float64 name="ke_t[9]" valueReference="140" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 9" unit="s" start="0"/>
    <Float64 name="ke_t[10]" valueReference="141" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 10" unit="s" start="0"/>
    <Float64 name="ke_t[11]" valueReference="142" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 11" unit="s" start="0"/>
    <Float64 name="ke_t[12]" valueReference="143" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 12" unit="s" start="0"/>
    <Float64 name="ke_t[13]" valueReference="144" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 13" unit="s" start="0"/>
    <Float64 name="ke_t[14]" valueReference="145" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 14" unit="s" start="0"/>
    <Float64 name="ke_t[15]" valueReference="146" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 15" unit="s" start="0"/>
    <Float64 name="ke_t[16]" valueReference="147" causality="parameter" variability="fixed" description="wall stiffness k_e table: time of row 16" unit="s" start="0"/>
    <Float64 name="ke_v[1]" valueReference="148" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 1" unit="N/m" start="0"/>
    <Float64 name="ke_v[2]" valueReference="149" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 2" unit="N/m" start="0"/>
    <Float64 name="ke_v[3]" valueReference="150" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 3" unit="N/m" start="0"/>
    <Float64 name="ke_v[4]" valueReference="151" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 4" unit="N/m" start="0"/>
    <Float64 name="ke_v[5]" valueReference="152" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 5" unit="N/m" start="0"/>
    <Float64 name="ke_v[6]" valueReference="153" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 6" unit="N/m" start="0"/>
    <Float64 name="ke_v[7]" valueReference="154" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 7" unit="N/m" start="0"/>
    <Float64 name="ke_v[8]" valueReference="155" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 8" unit="N/m" start="0"/>
    <Float64 name="ke_v[9]" valueReference="156" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 9" unit="N/m" start="0"/>
    <Float64 name="ke_v[10]" valueReference="157" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 10" unit="N/m" start="0"/>
    <Float64 name="ke_v[11]" valueReference="158" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 11" unit="N/m" start="0"/>
    <Float64 name="ke_v[12]" valueReference="159" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 12" unit="N/m" start="0"/>
    <Float64 name="ke_v[13]" valueReference="160" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 13" unit="N/m" start="0"/>
    <Float64 name="ke_v[14]" valueReference="161" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 14" unit="N/m" start="0"/>
    <Float64 name="ke_v[15]" valueReference="162" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 15" unit="N/m" start="0"/>
    <Float64 name="ke_v[16]" valueReference="163" causality="parameter" variability="fixed" description="wall stiffness k_e table: value of row 16" unit="N/m" start="0"/>
    <String name="xe_table_file" valueReference="70" causality="parameter" variability="fixed" description="wall location x_e table file (2 columns t, v or 5 columns t, a0..a3; empty: the xe_t, xe_v rows), read at initialization"><Start value=""/></String>
    <String name="ke_table_file" valueReference="71" causality="parameter" variability="fixed" description="wall stiffness k_e table file (2 columns t, v or 5 columns t, a0..a3; empty: the ke_t, ke_v rows), read at initialization"><Start value=""/></String>
    <Int32 name="xe_sines_n" valueReference="72" causality="parameter" variability="fixed" description="number of extra sinusoids of the wall location x_e profile, 0..16" start="0" min="0" max="16"/>
    <Int32 name="ke_sines_n" valueReference="73" causality="parameter" variability="fixed" description="number of extra sinusoids of the wall stiffness k_e profile, 0..16" start="0" min="0" max="16"/>
    <Float64 name="xe_chirp_amplitude" valueReference="80" causality="parameter" variability="fixed" description="chirp amplitude of the wall location x_e profile (0: no chirp)" unit="m" start="0"/>
    <Float64 name="xe_chirp_f0" valueReference="81" causality="parameter" variability="fixed" description="chirp start frequency of the wall location x_e profile" unit="Hz" start="0"/>
    <Float64 name="xe_chirp_rate" valueReference="82" causality="parameter" variability="fixed" description="chirp frequency rate of the wall location x_e profile" unit="Hz/s" start="0"/>
    <Float64 name="xe_chirp_t0" valueReference="83" causality="parameter" variability="fixed" description="chirp start time of the wall location x_e profile (zero before)" unit="s" start="0"/>
    <Float64 name="ke_chirp_amplitude" valueReference="84" causality="parameter" variability="fixed" description="chirp amplitude of the wall stiffness k_e profile (0: no chirp)" unit="N/m" start="0"/>
    <Float64 name="ke_chirp_f0" valueReference="85" causality="parameter" variability="fixed" description="chirp start frequency of the wall stiffness k_e profile" unit="Hz" start="0"/>
    <Float64 name="ke_chirp_rate" valueReference="86" causality="parameter" variability="fixed" description="chirp frequency rate of the wall stiffness k_e profile" unit="Hz/s" start="0"/>
    <Float64 name="ke_chirp_t0" valueReference="87" causality="parameter" variability="fixed" description="chirp start time of the wall stiffness k_e profile (zero before)" unit="s" start="0"/>
    <Float64 name="xe_sine_amplitude[1]" valueReference="200" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 1" unit="m" start="0"/>
    <Float64 name="xe_sine_amplitude[2]" valueReference="201" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 2" unit="m" start="0"/>
    <Float64 name="xe_sine_amplitude[3]" valueReference="202" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 3" unit="m" start="0"/>
    <Float64 name="xe_sine_amplitude[4]" valueReference="203" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 4" unit="m" start="0"/>
    <Float64 name="xe_sine_amplitude[5]" valueReference="204" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 5" unit="m" start="0"/>
    <Float64 name="xe_sine_amplitude[6]" valueReference="205" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 6" unit="m" start="0"/>
    <Float64 name="xe_sine_amplitude[7]" valueReference="206" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 7" unit="m" start="0"/>
    <Float64 name="xe_sine_amplitude[8]" valueReference="207" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 8" unit="m" start="0"/>
    <Float64 name="xe_sine_amplitude[9]" valueReference="208" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 9" unit="m" start="0"/>
    <Float64 name="xe_sine_amplitude[10]" valueReference="209" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 10" unit="m" start="0"/>
    <Float64 name="xe_sine_amplitude[11]" valueReference="210" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 11" unit="m" start="0"/>
    <Float64 name="xe_sine_amplitude[12]" valueReference="211" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 12" unit="m" start="0"/>
    <Float64 name="xe_sine_amplitude[13]" valueReference="212" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 13" unit="m" start="0"/>
    <Float64 name="xe_sine_amplitude[14]" valueReference="213" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 14" unit="m" start="0"/>
    <Float64 name="xe_sine_amplitude[15]" valueReference="214" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 15" unit="m" start="0"/>
    <Float64 name="xe_sine_amplitude[16]" valueReference="215" causality="parameter" variability="fixed" description="wall location x_e profile: amplitude of sinusoid 16" unit="m" start="0"/>
    <Float64 name="xe_sine_period[1]" valueReference="216" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 1" unit="s" start="1"/>
    <Float64 name="xe_sine_period[2]" valueReference="217" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 2" unit="s" start="1"/>
    <Float64 name="xe_sine_period[3]" valueReference="218" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 3" unit="s" start="1"/>
    <Float64 name="xe_sine_period[4]" valueReference="219" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 4" unit="s" start="1"/>
    <Float64 name="xe_sine_period[5]" valueReference="220" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 5" unit="s" start="1"/>
    <Float64 name="xe_sine_period[6]" valueReference="221" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 6" unit="s" start="1"/>
    <Float64 name="xe_sine_period[7]" valueReference="222" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 7" unit="s" start="1"/>
    <Float64 name="xe_sine_period[8]" valueReference="223" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 8" unit="s" start="1"/>
    <Float64 name="xe_sine_period[9]" valueReference="224" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 9" unit="s" start="1"/>
    <Float64 name="xe_sine_period[10]" valueReference="225" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 10" unit="s" start="1"/>
    <Float64 name="xe_sine_period[11]" valueReference="226" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 11" unit="s" start="1"/>
    <Float64 name="xe_sine_period[12]" valueReference="227" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 12" unit="s" start="1"/>
    <Float64 name="xe_sine_period[13]" valueReference="228" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 13" unit="s" start="1"/>
    <Float64 name="xe_sine_period[14]" valueReference="229" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 14" unit="s" start="1"/>
    <Float64 name="xe_sine_period[15]" valueReference="230" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 15" unit="s" start="1"/>
    <Float64 name="xe_sine_period[16]" valueReference="231" causality="parameter" variability="fixed" description="wall location x_e profile: period (&gt; 0) of sinusoid 16" unit="s" start="1"/>
    <Float64 name="xe_sine_phase[1]" valueReference="232" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 1" unit="s" start="0"/>
    <Float64 name="xe_sine_phase[2]" valueReference="233" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 2" unit="s" start="0"/>
    <Float64 name="xe_sine_phase[3]" valueReference="234" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 3" unit="s" start="0"/>
    <Float64 name="xe_sine_phase[4]" valueReference="235" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 4" unit="s" start="0"/>
    <Float64 name="xe_sine_phase[5]" valueReference="236" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 5" unit="s" start="0"/>
    <Float64 name="xe_sine_phase[6]" valueReference="237" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 6" unit="s" start="0"/>
    <Float64 name="xe_sine_phase[7]" valueReference="238" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 7" unit="s" start="0"/>
    <Float64 name="xe_sine_phase[8]" valueReference="239" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 8" unit="s" start="0"/>
    <Float64 name="xe_sine_phase[9]" valueReference="240" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 9" unit="s" start="0"/>
    <Float64 name="xe_sine_phase[10]" valueReference="241" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 10" unit="s" start="0"/>
    <Float64 name="xe_sine_phase[11]" valueReference="242" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 11" unit="s" start="0"/>
    <Float64 name="xe_sine_phase[12]" valueReference="243" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 12" unit="s" start="0"/>
    <Float64 name="xe_sine_phase[13]" valueReference="244" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 13" unit="s" start="0"/>
    <Float64 name="xe_sine_phase[14]" valueReference="245" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 14" unit="s" start="0"/>
    <Float64 name="xe_sine_phase[15]" valueReference="246" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 15" unit="s" start="0"/>
    <Float64 name="xe_sine_phase[16]" valueReference="247" causality="parameter" variability="fixed" description="wall location x_e profile: time shift of sinusoid 16" unit="s" start="0"/>
    <Float64 name="ke_sine_amplitude[1]" valueReference="248" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 1" unit="N/m" start="0"/>
    <Float64 name="ke_sine_amplitude[2]" valueReference="249" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 2" unit="N/m" start="0"/>
    <Float64 name="ke_sine_amplitude[3]" valueReference="250" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 3" unit="N/m" start="0"/>
    <Float64 name="ke_sine_amplitude[4]" valueReference="251" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 4" unit="N/m" start="0"/>
    <Float64 name="ke_sine_amplitude[5]" valueReference="252" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 5" unit="N/m" start="0"/>
    <Float64 name="ke_sine_amplitude[6]" valueReference="253" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 6" unit="N/m" start="0"/>
    <Float64 name="ke_sine_amplitude[7]" valueReference="254" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 7" unit="N/m" start="0"/>
    <Float64 name="ke_sine_amplitude[8]" valueReference="255" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 8" unit="N/m" start="0"/>
    <Float64 name="ke_sine_amplitude[9]" valueReference="256" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 9" unit="N/m" start="0"/>
    <Float64 name="ke_sine_amplitude[10]" valueReference="257" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 10" unit="N/m" start="0"/>
    <Float64 name="ke_sine_amplitude[11]" valueReference="258" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 11" unit="N/m" start="0"/>
    <Float64 name="ke_sine_amplitude[12]" valueReference="259" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 12" unit="N/m" start="0"/>
    <Float64 name="ke_sine_amplitude[13]" valueReference="260" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 13" unit="N/m" start="0"/>
    <Float64 name="ke_sine_amplitude[14]" valueReference="261" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 14" unit="N/m" start="0"/>
    <Float64 name="ke_sine_amplitude[15]" valueReference="262" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 15" unit="N/m" start="0"/>
    <Float64 name="ke_sine_amplitude[16]" valueReference="263" causality="parameter" variability="fixed" description="wall stiffness k_e profile: amplitude of sinusoid 16" unit="N/m" start="0"/>
    <Float64 name="ke_sine_period[1]" valueReference="264" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 1" unit="s" start="1"/>
    <Float64 name="ke_sine_period[2]" valueReference="265" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 2" unit="s" start="1"/>
    <Float64 name="ke_sine_period[3]" valueReference="266" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 3" unit="s" start="1"/>
    <Float64 name="ke_sine_period[4]" valueReference="267" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 4" unit="s" start="1"/>
    <Float64 name="ke_sine_period[5]" valueReference="268" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 5" unit="s" start="1"/>
    <Float64 name="ke_sine_period[6]" valueReference="269" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 6" unit="s" start="1"/>
    <Float64 name="ke_sine_period[7]" valueReference="270" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 7" unit="s" start="1"/>
    <Float64 name="ke_sine_period[8]" valueReference="271" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 8" unit="s" start="1"/>
    <Float64 name="ke_sine_period[9]" valueReference="272" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 9" unit="s" start="1"/>
    <Float64 name="ke_sine_period[10]" valueReference="273" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 10" unit="s" start="1"/>
    <Float64 name="ke_sine_period[11]" valueReference="274" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 11" unit="s" start="1"/>
    <Float64 name="ke_sine_period[12]" valueReference="275" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 12" unit="s" start="1"/>
    <Float64 name="ke_sine_period[13]" valueReference="276" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 13" unit="s" start="1"/>
    <Float64 name="ke_sine_period[14]" valueReference="277" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 14" unit="s" start="1"/>
    <Float64 name="ke_sine_period[15]" valueReference="278" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 15" unit="s" start="1"/>
    <Float64 name="ke_sine_period[16]" valueReference="279" causality="parameter" variability="fixed" description="wall stiffness k_e profile: period (&gt; 0) of sinusoid 16" unit="s" start="1"/>
    <Float64 name="ke_sine_phase[1]" valueReference="280" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 1" unit="s" start="0"/>
    <Float64 name="ke_sine_phase[2]" valueReference="281" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 2" unit="s" start="0"/>
    <Float64 name="ke_sine_phase[3]" valueReference="282" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 3" unit="s" start="0"/>
    <Float64 name="ke_sine_phase[4]" valueReference="283" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 4" unit="s" start="0"/>
    <Float64 name="ke_sine_phase[5]" valueReference="284" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 5" unit="s" start="0"/>
    <Float64 name="ke_sine_phase[6]" valueReference="285" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 6" unit="s" start="0"/>
    <Float64 name="ke_sine_phase[7]" valueReference="286" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 7" unit="s" start="0"/>
    <Float64 name="ke_sine_phase[8]" valueReference="287" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 8" unit="s" start="0"/>
    <Float64 name="ke_sine_phase[9]" valueReference="288" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 9" unit="s" start="0"/>
    <Float64 name="ke_sine_phase[10]" valueReference="289" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 10" unit="s" start="0"/>
    <Float64 name="ke_sine_phase[11]" valueReference="290" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 11" unit="s" start="0"/>
    <Float64 name="ke_sine_phase[12]" valueReference="291" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 12" unit="s" start="0"/>
    <Float64 name="ke_sine_phase[13]" valueReference="292" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 13" unit="s" start="0"/>
    <Float64 name="ke_sine_phase[14]" valueReference="293" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 14" unit="s" start="0"/>
    <Float64 name="ke_sine_phase[15]" valueReference="294" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 15" unit="s" start="0"/>
    <Float64 name="ke_sine_phase[16]" valueReference="295" causality="parameter" variability="fixed" description="wall stiffness k_e profile: time shift of sinusoid 16" unit="s" start="0"/>
  </ModelVariables>

  <ModelStructure>
    <Output valueReference="10" dependencies=""/>
    <Output valueReference="11" dependencies=""/>
    <Output valueReference="12" dependencies=""/>
    <Output valueReference="13" dependencies=""/>
    <Output valueReference="14" dependencies=""/>
    <Output valueReference="15" dependencies=""/>
    <Output valueReference="16" dependencies=""/>
    <Output valueReference="17" dependencies=""/>
    <Output valueReference="18" dependencies=""/>
    <Output valueReference="19" dependencies=""/>
    <Output valueReference="20" dependencies=""/>
    <InitialUnknown valueReference="10"/>
    <InitialUnknown valueReference="11"/>
    <InitialUnknown valueReference="12"/>
    <InitialUnknown valueReference="13"/>
    <InitialUnknown valueReference="14"/>
    <InitialUnknown valueReference="15"/>
    <InitialUnknown valueReference="16"/>
    <InitialUnknown valueReference="17"/>
    <InitialUnknown valueReference="18"/>
    <InitialUnknown valueReference="19"/>
    <InitialUnknown valueReference="20"/>
  </ModelStructure>

</fmiModelDescription>
