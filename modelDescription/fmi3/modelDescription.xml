<?xml version="1.0" encoding="UTF-8"?>
<!-- Generated from fmu/src/table.rs by the write-model-description binary of funnel-mrac-fmu-tools; do not edit. -->
<fmiModelDescription fmiVersion="3.0" modelName="FunnelMRAC" instantiationToken="{1e371ea0-f1b7-50a1-b5e8-c6329272d519}" description="Robust multi-constraint funnel MRAC flight controller for the X8 octocopter (Theorem IV.1)" author="funnel-mrac" version="0.1.0" generationTool="funnel-mrac-fmu 0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="FunnelMRAC"
    needsExecutionTool="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canGetAndSetFMUState="true"
    canSerializeFMUState="true"
    providesDirectionalDerivatives="false"
    providesAdjointDerivatives="false"
    providesPerElementDependencies="false"
    canHandleVariableCommunicationStepSize="true"
    hasEventMode="true"
    providesIntermediateUpdate="false"
    mightReturnEarlyFromDoStep="false"
    canReturnEarlyAfterIntermediateUpdate="false"
    providesEvaluateDiscreteStates="false"/>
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
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit rad="1" s="-1"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <Float64Type name="Metre" unit="m"/>
    <Float64Type name="MetrePerSecond" unit="m/s"/>
    <Float64Type name="MetrePerSecondSquared" unit="m/s2"/>
    <Float64Type name="Radian" unit="rad"/>
    <Float64Type name="RadianPerSecond" unit="rad/s"/>
    <Float64Type name="Newton" unit="N"/>
    <Float64Type name="NewtonMetre" unit="N.m"/>
    <Float64Type name="Kilogram" unit="kg"/>
    <Float64Type name="Second" unit="s"/>
    <EnumerationType name="ControllerKind">
      <Item name="funnel" value="1" description="robust MRAC with the funnel constraint (Theorem IV.1)"/>
      <Item name="classical" value="2" description="the same MRAC without the funnel (H = 1)"/>
      <Item name="baseline" value="3" description="the same pipeline with adaptation off"/>
    </EnumerationType>
    <EnumerationType name="ReferenceSource">
      <Item name="mission" value="1" description="sample the mission trajectory (mission_file)"/>
      <Item name="external" value="2" description="follow the cmd.* inputs"/>
    </EnumerationType>
    <EnumerationType name="YawReference">
      <Item name="smooth" value="1" description="C² in value, rate and acceleration: starts at rest at the measured yaw, absorbs every step of the target"/>
      <Item name="tangent_step" value="2" description="the reference simulator's rule: tangent heading, held at low speed, cmd.yaw as it is (steps included)"/>
    </EnumerationType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="state-machine transitions, configuration summary, FMU state save/restore"/>
    <Category name="logStatusWarning" description="warnings, e.g. the funnel constraint H reaching 0 (a call returning fmi3Warning always logs why), or a communication step longer than the 10 ms the loop tolerates (once per run)"/>
    <Category name="logStatusError" description="errors: illegal calls, bad values, invalid configuration (always logged)"/>
    <Category name="logStatusFatal" description="fatal errors: an internal panic (always logged)"/>
    <Category name="logAll" description="every message"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="21.5" stepSize="0.005"/>
  <ModelVariables>
    <Float64 name="time" valueReference="1000000" description="simulation time" causality="independent" variability="continuous"/>
    <Float64 name="pos.x" valueReference="0" description="measured position of the tracking point, NED x" causality="input" variability="continuous" declaredType="Metre" min="-1e5" max="1e5" start="0"/>
    <Float64 name="pos.y" valueReference="1" description="measured position of the tracking point, NED y" causality="input" variability="continuous" declaredType="Metre" min="-1e5" max="1e5" start="0"/>
    <Float64 name="pos.z" valueReference="2" description="measured position of the tracking point, NED z" causality="input" variability="continuous" declaredType="Metre" min="-1e5" max="1e5" start="0"/>
    <Float64 name="vel.x" valueReference="3" description="measured velocity of the tracking point, NED x" causality="input" variability="continuous" declaredType="MetrePerSecond" min="-1e3" max="1e3" start="0"/>
    <Float64 name="vel.y" valueReference="4" description="measured velocity of the tracking point, NED y" causality="input" variability="continuous" declaredType="MetrePerSecond" min="-1e3" max="1e3" start="0"/>
    <Float64 name="vel.z" valueReference="5" description="measured velocity of the tracking point, NED z" causality="input" variability="continuous" declaredType="MetrePerSecond" min="-1e3" max="1e3" start="0"/>
    <Float64 name="quat.w" valueReference="6" description="attitude quaternion body FRD → NED, component w (unit norm within 1e-3)" causality="input" variability="continuous" start="1"/>
    <Float64 name="quat.x" valueReference="7" description="attitude quaternion body FRD → NED, component x (unit norm within 1e-3)" causality="input" variability="continuous" start="0"/>
    <Float64 name="quat.y" valueReference="8" description="attitude quaternion body FRD → NED, component y (unit norm within 1e-3)" causality="input" variability="continuous" start="0"/>
    <Float64 name="quat.z" valueReference="9" description="attitude quaternion body FRD → NED, component z (unit norm within 1e-3)" causality="input" variability="continuous" start="0"/>
    <Float64 name="omega.x" valueReference="10" description="measured body rate, FRD x" causality="input" variability="continuous" declaredType="RadianPerSecond" min="-1e3" max="1e3" start="0"/>
    <Float64 name="omega.y" valueReference="11" description="measured body rate, FRD y" causality="input" variability="continuous" declaredType="RadianPerSecond" min="-1e3" max="1e3" start="0"/>
    <Float64 name="omega.z" valueReference="12" description="measured body rate, FRD z" causality="input" variability="continuous" declaredType="RadianPerSecond" min="-1e3" max="1e3" start="0"/>
    <Float64 name="cmd.pos.x" valueReference="13" description="external reference position, NED x (used only when reference = external)" causality="input" variability="continuous" declaredType="Metre" min="-1e5" max="1e5" start="0"/>
    <Float64 name="cmd.pos.y" valueReference="14" description="external reference position, NED y (used only when reference = external)" causality="input" variability="continuous" declaredType="Metre" min="-1e5" max="1e5" start="0"/>
    <Float64 name="cmd.pos.z" valueReference="15" description="external reference position, NED z (used only when reference = external)" causality="input" variability="continuous" declaredType="Metre" min="-1e5" max="1e5" start="0"/>
    <Float64 name="cmd.vel.x" valueReference="16" description="external reference velocity, NED x (used only when reference = external)" causality="input" variability="continuous" declaredType="MetrePerSecond" min="-1e3" max="1e3" start="0"/>
    <Float64 name="cmd.vel.y" valueReference="17" description="external reference velocity, NED y (used only when reference = external)" causality="input" variability="continuous" declaredType="MetrePerSecond" min="-1e3" max="1e3" start="0"/>
    <Float64 name="cmd.vel.z" valueReference="18" description="external reference velocity, NED z (used only when reference = external)" causality="input" variability="continuous" declaredType="MetrePerSecond" min="-1e3" max="1e3" start="0"/>
    <Float64 name="cmd.acc.x" valueReference="19" description="external reference acceleration, NED x (used only when reference = external)" causality="input" variability="continuous" declaredType="MetrePerSecondSquared" min="-1e4" max="1e4" start="0"/>
    <Float64 name="cmd.acc.y" valueReference="20" description="external reference acceleration, NED y (used only when reference = external)" causality="input" variability="continuous" declaredType="MetrePerSecondSquared" min="-1e4" max="1e4" start="0"/>
    <Float64 name="cmd.acc.z" valueReference="21" description="external reference acceleration, NED z (used only when reference = external)" causality="input" variability="continuous" declaredType="MetrePerSecondSquared" min="-1e4" max="1e4" start="0"/>
    <Float64 name="cmd.yaw" valueReference="22" description="external reference yaw (used only when reference = external)" causality="input" variability="continuous" declaredType="Radian" min="-1e6" max="1e6" start="0"/>
    <Float64 name="motor.thrust[1]" valueReference="23" description="motor 1 thrust after saturation" causality="output" variability="continuous" initial="calculated" declaredType="Newton"/>
    <Float64 name="motor.thrust[2]" valueReference="24" description="motor 2 thrust after saturation" causality="output" variability="continuous" initial="calculated" declaredType="Newton"/>
    <Float64 name="motor.thrust[3]" valueReference="25" description="motor 3 thrust after saturation" causality="output" variability="continuous" initial="calculated" declaredType="Newton"/>
    <Float64 name="motor.thrust[4]" valueReference="26" description="motor 4 thrust after saturation" causality="output" variability="continuous" initial="calculated" declaredType="Newton"/>
    <Float64 name="motor.thrust[5]" valueReference="27" description="motor 5 thrust after saturation" causality="output" variability="continuous" initial="calculated" declaredType="Newton"/>
    <Float64 name="motor.thrust[6]" valueReference="28" description="motor 6 thrust after saturation" causality="output" variability="continuous" initial="calculated" declaredType="Newton"/>
    <Float64 name="motor.thrust[7]" valueReference="29" description="motor 7 thrust after saturation" causality="output" variability="continuous" initial="calculated" declaredType="Newton"/>
    <Float64 name="motor.thrust[8]" valueReference="30" description="motor 8 thrust after saturation" causality="output" variability="continuous" initial="calculated" declaredType="Newton"/>
    <Float64 name="motor.requested[1]" valueReference="31" description="motor 1 thrust the mixer requests, before saturation" causality="output" variability="continuous" initial="calculated" declaredType="Newton"/>
    <Float64 name="motor.requested[2]" valueReference="32" description="motor 2 thrust the mixer requests, before saturation" causality="output" variability="continuous" initial="calculated" declaredType="Newton"/>
    <Float64 name="motor.requested[3]" valueReference="33" description="motor 3 thrust the mixer requests, before saturation" causality="output" variability="continuous" initial="calculated" declaredType="Newton"/>
    <Float64 name="motor.requested[4]" valueReference="34" description="motor 4 thrust the mixer requests, before saturation" causality="output" variability="continuous" initial="calculated" declaredType="Newton"/>
    <Float64 name="motor.requested[5]" valueReference="35" description="motor 5 thrust the mixer requests, before saturation" causality="output" variability="continuous" initial="calculated" declaredType="Newton"/>
    <Float64 name="motor.requested[6]" valueReference="36" description="motor 6 thrust the mixer requests, before saturation" causality="output" variability="continuous" initial="calculated" declaredType="Newton"/>
    <Float64 name="motor.requested[7]" valueReference="37" description="motor 7 thrust the mixer requests, before saturation" causality="output" variability="continuous" initial="calculated" declaredType="Newton"/>
    <Float64 name="motor.requested[8]" valueReference="38" description="motor 8 thrust the mixer requests, before saturation" causality="output" variability="continuous" initial="calculated" declaredType="Newton"/>
    <Float64 name="motor.command[1]" valueReference="39" description="motor 1 normalized motor command 0–1" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="motor.command[2]" valueReference="40" description="motor 2 normalized motor command 0–1" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="motor.command[3]" valueReference="41" description="motor 3 normalized motor command 0–1" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="motor.command[4]" valueReference="42" description="motor 4 normalized motor command 0–1" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="motor.command[5]" valueReference="43" description="motor 5 normalized motor command 0–1" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="motor.command[6]" valueReference="44" description="motor 6 normalized motor command 0–1" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="motor.command[7]" valueReference="45" description="motor 7 normalized motor command 0–1" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="motor.command[8]" valueReference="46" description="motor 8 normalized motor command 0–1" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="u.thrust" valueReference="47" description="collective thrust u1" causality="output" variability="continuous" initial="calculated" declaredType="Newton"/>
    <Float64 name="u.moment.x" valueReference="48" description="body moment, FRD x" causality="output" variability="continuous" initial="calculated" declaredType="NewtonMetre"/>
    <Float64 name="u.moment.y" valueReference="49" description="body moment, FRD y" causality="output" variability="continuous" initial="calculated" declaredType="NewtonMetre"/>
    <Float64 name="u.moment.z" valueReference="50" description="body moment, FRD z" causality="output" variability="continuous" initial="calculated" declaredType="NewtonMetre"/>
    <Float64 name="ref.pos.x" valueReference="51" description="reference-model position p_ref, NED x" causality="output" variability="continuous" initial="calculated" declaredType="Metre"/>
    <Float64 name="ref.pos.y" valueReference="52" description="reference-model position p_ref, NED y" causality="output" variability="continuous" initial="calculated" declaredType="Metre"/>
    <Float64 name="ref.pos.z" valueReference="53" description="reference-model position p_ref, NED z" causality="output" variability="continuous" initial="calculated" declaredType="Metre"/>
    <Float64 name="ref.vel.x" valueReference="54" description="reference-model velocity v_ref, NED x" causality="output" variability="continuous" initial="calculated" declaredType="MetrePerSecond"/>
    <Float64 name="ref.vel.y" valueReference="55" description="reference-model velocity v_ref, NED y" causality="output" variability="continuous" initial="calculated" declaredType="MetrePerSecond"/>
    <Float64 name="ref.vel.z" valueReference="56" description="reference-model velocity v_ref, NED z" causality="output" variability="continuous" initial="calculated" declaredType="MetrePerSecond"/>
    <Float64 name="user.pos.x" valueReference="57" description="user trajectory position (mission sample or cmd.pos), NED x" causality="output" variability="continuous" initial="calculated" declaredType="Metre"/>
    <Float64 name="user.pos.y" valueReference="58" description="user trajectory position (mission sample or cmd.pos), NED y" causality="output" variability="continuous" initial="calculated" declaredType="Metre"/>
    <Float64 name="user.pos.z" valueReference="59" description="user trajectory position (mission sample or cmd.pos), NED z" causality="output" variability="continuous" initial="calculated" declaredType="Metre"/>
    <Float64 name="user.vel.x" valueReference="60" description="user trajectory velocity (mission sample or cmd.vel), NED x" causality="output" variability="continuous" initial="calculated" declaredType="MetrePerSecond"/>
    <Float64 name="user.vel.y" valueReference="61" description="user trajectory velocity (mission sample or cmd.vel), NED y" causality="output" variability="continuous" initial="calculated" declaredType="MetrePerSecond"/>
    <Float64 name="user.vel.z" valueReference="62" description="user trajectory velocity (mission sample or cmd.vel), NED z" causality="output" variability="continuous" initial="calculated" declaredType="MetrePerSecond"/>
    <Float64 name="user.yaw" valueReference="63" description="user yaw reference" causality="output" variability="continuous" initial="calculated" declaredType="Radian"/>
    <Float64 name="error.norm" valueReference="64" description="‖x − x_ref‖, x = [p; v]" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="error.user_norm" valueReference="65" description="‖[p; v] − [p_user; v_user]‖, the tracking error" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="funnel.weighted_error" valueReference="66" description="eᵀMe (0 without funnel)" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="funnel.diameter" valueReference="67" description="funnel diameter η_max − η² (1 without funnel)" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="funnel.eta" valueReference="68" description="η (0 without funnel)" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="funnel.H" valueReference="69" description="funnel constraint H(t, e) of eq. (9), must stay &gt; 0 (1 without funnel)" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="funnel.xi" valueReference="70" description="ξ of eq. (18) (0 without funnel)" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="funnel.lambda_sat" valueReference="71" description="λ_sat of eq. (13) (0 without funnel)" causality="output" variability="continuous" initial="calculated"/>
    <Int32 name="funnel.case" valueReference="72" description="η-law case: 0 inactive, 1..5 = (16a)..(16e)" causality="output" variability="discrete" initial="calculated"/>
    <Float64 name="adapt.norm.Kx" valueReference="73" description="Frobenius norm of the outer-loop adaptive gain K̂x" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="adapt.norm.Kr" valueReference="74" description="Frobenius norm of the outer-loop adaptive gain K̂r" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="adapt.norm.Theta" valueReference="75" description="Frobenius norm of the outer-loop adaptive gain Θ̂" causality="output" variability="continuous" initial="calculated"/>
    <Enumeration name="controller" valueReference="76" description="control law; when set it overrides the gains file's `controller` field" causality="parameter" variability="fixed" initial="exact" declaredType="ControllerKind" start="1"/>
    <Enumeration name="reference" valueReference="77" description="user trajectory source: the mission file, or the cmd.* inputs" causality="parameter" variability="fixed" initial="exact" declaredType="ReferenceSource" start="1"/>
    <String name="gains_file" valueReference="78" description="gains JSON file; empty = resources/gains/&lt;controller&gt;.json; relative paths are tried in the working directory, then in resources/" causality="parameter" variability="fixed" initial="exact">
      <Start value=""/>
    </String>
    <String name="mission_file" valueReference="79" description="mission JSON file; empty = resources/missions/lemniscate.json; relative paths as for gains_file" causality="parameter" variability="fixed" initial="exact">
      <Start value=""/>
    </String>
    <Float64 name="funnel.eta_max" valueReference="80" description="η_max of the funnel H = η_max − η² − eᵀMe (eq. 9); overrides the gains file when set (start = the shipped funnel gains)" causality="parameter" variability="fixed" initial="exact" start="0.45"/>
    <Float64 name="funnel.delta1" valueReference="81" description="δ1: lower bound η² ≥ δ1 (eq. 16c); overrides the gains file when set (start = the shipped funnel gains)" causality="parameter" variability="fixed" initial="exact" start="0.1"/>
    <Float64 name="funnel.delta2" valueReference="82" description="δ2: near-boundary threshold H ≤ δ2 (eq. 16a); overrides the gains file when set (start = the shipped funnel gains)" causality="parameter" variability="fixed" initial="exact" start="0.1"/>
    <Float64 name="funnel.delta3" valueReference="83" description="δ3: upper bound η² ≤ η_max − δ3 (eq. 16d); must exceed δ2 and e_min; overrides the gains file when set (start = the shipped funnel gains)" causality="parameter" variability="fixed" initial="exact" start="0.15"/>
    <Float64 name="funnel.diameter0" valueReference="84" description="initial funnel diameter η_max − η(t0)², in [δ3, η_max − δ1]; overrides the gains file when set (start = the shipped funnel gains)" causality="parameter" variability="fixed" initial="exact" start="0.25"/>
    <Float64 name="funnel.e_min" valueReference="85" description="e_min: η is frozen while ‖e‖ ≤ e_min (eq. 16e); overrides the gains file when set (start = the shipped funnel gains)" causality="parameter" variability="fixed" initial="exact" start="0.0001"/>
    <Float64 name="funnel.u_max" valueReference="86" description="u_max of ξ (eq. 18); overrides the gains file when set (start = the shipped funnel gains)" causality="parameter" variability="fixed" initial="exact" declaredType="Newton" start="45"/>
    <Float64 name="funnel.u_min" valueReference="87" description="u_min of ξ (eq. 18); overrides the gains file when set (start = the shipped funnel gains)" causality="parameter" variability="fixed" initial="exact" declaredType="Newton" start="2.4"/>
    <Float64 name="funnel.du_min" valueReference="88" description="Δu_min of ξ (eq. 18); overrides the gains file when set (start = the shipped funnel gains)" causality="parameter" variability="fixed" initial="exact" declaredType="Newton" start="1"/>
    <Float64 name="funnel.nu" valueReference="89" description="ν of λ_sat (eq. 13); must be &lt; λmin(Q); overrides the gains file when set (start = the shipped funnel gains)" causality="parameter" variability="fixed" initial="exact" start="0"/>
    <Float64 name="vehicle.mass" valueReference="90" description="m̂, the vehicle mass the controller assumes; overrides the gains file when set (start = the shipped funnel gains)" causality="parameter" variability="fixed" initial="exact" declaredType="Kilogram" start="2.025"/>
    <Boolean name="funnel.warn_on_violation" valueReference="91" description="true: a funnel violation (H ≤ 0) makes fmi3DoStep return fmi3Warning; false: it is logged as an event (logEvents) and the step returns fmi3OK, for masters that stop at the first warning" causality="parameter" variability="fixed" initial="exact" start="true"/>
    <Enumeration name="yaw_reference" valueReference="92" description="yaw reference: smooth (C², default) or tangent_step (the reference simulator's steps); when set it overrides the gains file's `yaw_reference` field" causality="parameter" variability="fixed" initial="exact" declaredType="YawReference" start="1"/>
    <Float64 name="latency" valueReference="93" description="beyond the paper: the loop's latency, from the instant the measurement inputs were taken to the instant the thrust computed from them starts to act; &gt; 0 predicts the measurement over it (fmu/README.md, &quot;Latency compensation&quot;); 0 = the paper's controller" causality="parameter" variability="fixed" initial="exact" declaredType="Second" min="0e0" max="5e-2" start="0"/>
    <Clock name="tick" valueReference="1000001" description="the controller's tick: activated in Event Mode at time t, the outputs are the tick at t from the inputs set in that event" causality="input" variability="discrete" intervalVariability="constant" intervalDecimal="0.005"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="23" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="24" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="25" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="26" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="27" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="28" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="29" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="30" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="31" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="32" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="33" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="34" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="35" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="36" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="37" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="38" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="39" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="40" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="41" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="42" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="43" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="44" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="45" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="46" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="47" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="48" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="49" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="50" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="51" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="52" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="53" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="54" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="55" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="56" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="57" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="58" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="59" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="60" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="61" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="62" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="63" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="64" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="65" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="66" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="67" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="68" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="69" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="70" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="71" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="72" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="73" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="74" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <Output valueReference="75" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22"/>
    <InitialUnknown valueReference="23"/>
    <InitialUnknown valueReference="24"/>
    <InitialUnknown valueReference="25"/>
    <InitialUnknown valueReference="26"/>
    <InitialUnknown valueReference="27"/>
    <InitialUnknown valueReference="28"/>
    <InitialUnknown valueReference="29"/>
    <InitialUnknown valueReference="30"/>
    <InitialUnknown valueReference="31"/>
    <InitialUnknown valueReference="32"/>
    <InitialUnknown valueReference="33"/>
    <InitialUnknown valueReference="34"/>
    <InitialUnknown valueReference="35"/>
    <InitialUnknown valueReference="36"/>
    <InitialUnknown valueReference="37"/>
    <InitialUnknown valueReference="38"/>
    <InitialUnknown valueReference="39"/>
    <InitialUnknown valueReference="40"/>
    <InitialUnknown valueReference="41"/>
    <InitialUnknown valueReference="42"/>
    <InitialUnknown valueReference="43"/>
    <InitialUnknown valueReference="44"/>
    <InitialUnknown valueReference="45"/>
    <InitialUnknown valueReference="46"/>
    <InitialUnknown valueReference="47"/>
    <InitialUnknown valueReference="48"/>
    <InitialUnknown valueReference="49"/>
    <InitialUnknown valueReference="50"/>
    <InitialUnknown valueReference="51"/>
    <InitialUnknown valueReference="52"/>
    <InitialUnknown valueReference="53"/>
    <InitialUnknown valueReference="54"/>
    <InitialUnknown valueReference="55"/>
    <InitialUnknown valueReference="56"/>
    <InitialUnknown valueReference="57"/>
    <InitialUnknown valueReference="58"/>
    <InitialUnknown valueReference="59"/>
    <InitialUnknown valueReference="60"/>
    <InitialUnknown valueReference="61"/>
    <InitialUnknown valueReference="62"/>
    <InitialUnknown valueReference="63"/>
    <InitialUnknown valueReference="64"/>
    <InitialUnknown valueReference="65"/>
    <InitialUnknown valueReference="66"/>
    <InitialUnknown valueReference="67"/>
    <InitialUnknown valueReference="68"/>
    <InitialUnknown valueReference="69"/>
    <InitialUnknown valueReference="70"/>
    <InitialUnknown valueReference="71"/>
    <InitialUnknown valueReference="72"/>
    <InitialUnknown valueReference="73"/>
    <InitialUnknown valueReference="74"/>
    <InitialUnknown valueReference="75"/>
  </ModelStructure>
</fmiModelDescription>
