<?xml version="1.0" encoding="UTF-8"?>
<!-- Generated from fmu/src/table.rs by the write-model-description binary of funnel-mrac-fmu-tools; do not edit. -->
<fmiModelDescription fmiVersion="2.0" modelName="FunnelMRAC" guid="{d43ba8c1-59de-59d5-8d8c-116ac97a2bfe}" description="Robust multi-constraint funnel MRAC flight controller for the airframe `quad` (4 motors) (Theorem IV.1)" author="funnel-mrac" version="0.1.0" generationTool="funnel-mrac-fmu 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="FunnelMRAC"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="false"/>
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
    <SimpleType name="ControllerKind">
      <Enumeration>
        <Item name="funnel" value="1" description="robust MRAC with the funnel constraint (Theorem IV.1)"/>
        <Item name="classical" value="2" description="the same MRAC without the funnel (H = 1)"/>
        <Item name="baseline" value="3" description="the same pipeline with adaptation off"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="ReferenceSource">
      <Enumeration>
        <Item name="mission" value="1" description="sample the mission trajectory (mission_file)"/>
        <Item name="external" value="2" description="follow the cmd.* inputs"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="YawReference">
      <Enumeration>
        <Item name="smooth" value="1" description="C² in value, rate and acceleration: starts at rest at the measured yaw, absorbs every step of the target"/>
        <Item name="tangent_step" value="2" description="the reference simulator's rule: tangent heading, held at low speed, cmd.yaw as it is (steps included)"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="state-machine transitions, configuration summary, FMU state save/restore"/>
    <Category name="logStatusWarning" description="warnings, e.g. the funnel constraint H reaching 0 (a call returning fmi2Warning always logs why), or a communication step longer than the 10 ms the loop tolerates (once per run)"/>
    <Category name="logStatusError" description="errors: illegal calls, bad values, invalid configuration (always logged)"/>
    <Category name="logStatusFatal" description="fatal errors: an internal panic (always logged)"/>
    <Category name="logAll" description="every message"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="21.5" stepSize="0.005"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="pos.x" valueReference="0" description="measured position of the tracking point, NED x" causality="input" variability="continuous">
      <Real unit="m" min="-1e5" max="1e5" start="0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="pos.y" valueReference="1" description="measured position of the tracking point, NED y" causality="input" variability="continuous">
      <Real unit="m" min="-1e5" max="1e5" start="0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="pos.z" valueReference="2" description="measured position of the tracking point, NED z" causality="input" variability="continuous">
      <Real unit="m" min="-1e5" max="1e5" start="0"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="vel.x" valueReference="3" description="measured velocity of the tracking point, NED x" causality="input" variability="continuous">
      <Real unit="m/s" min="-1e3" max="1e3" start="0"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="vel.y" valueReference="4" description="measured velocity of the tracking point, NED y" causality="input" variability="continuous">
      <Real unit="m/s" min="-1e3" max="1e3" start="0"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="vel.z" valueReference="5" description="measured velocity of the tracking point, NED z" causality="input" variability="continuous">
      <Real unit="m/s" min="-1e3" max="1e3" start="0"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="quat.w" valueReference="6" description="attitude quaternion body FRD → NED, component w (unit norm within 1e-3)" causality="input" variability="continuous">
      <Real start="1"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="quat.x" valueReference="7" description="attitude quaternion body FRD → NED, component x (unit norm within 1e-3)" causality="input" variability="continuous">
      <Real start="0"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="quat.y" valueReference="8" description="attitude quaternion body FRD → NED, component y (unit norm within 1e-3)" causality="input" variability="continuous">
      <Real start="0"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="quat.z" valueReference="9" description="attitude quaternion body FRD → NED, component z (unit norm within 1e-3)" causality="input" variability="continuous">
      <Real start="0"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="omega.x" valueReference="10" description="measured body rate, FRD x" causality="input" variability="continuous">
      <Real unit="rad/s" min="-1e3" max="1e3" start="0"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="omega.y" valueReference="11" description="measured body rate, FRD y" causality="input" variability="continuous">
      <Real unit="rad/s" min="-1e3" max="1e3" start="0"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="omega.z" valueReference="12" description="measured body rate, FRD z" causality="input" variability="continuous">
      <Real unit="rad/s" min="-1e3" max="1e3" start="0"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="cmd.pos.x" valueReference="13" description="external reference position, NED x (used only when reference = external)" causality="input" variability="continuous">
      <Real unit="m" min="-1e5" max="1e5" start="0"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="cmd.pos.y" valueReference="14" description="external reference position, NED y (used only when reference = external)" causality="input" variability="continuous">
      <Real unit="m" min="-1e5" max="1e5" start="0"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="cmd.pos.z" valueReference="15" description="external reference position, NED z (used only when reference = external)" causality="input" variability="continuous">
      <Real unit="m" min="-1e5" max="1e5" start="0"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="cmd.vel.x" valueReference="16" description="external reference velocity, NED x (used only when reference = external)" causality="input" variability="continuous">
      <Real unit="m/s" min="-1e3" max="1e3" start="0"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="cmd.vel.y" valueReference="17" description="external reference velocity, NED y (used only when reference = external)" causality="input" variability="continuous">
      <Real unit="m/s" min="-1e3" max="1e3" start="0"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="cmd.vel.z" valueReference="18" description="external reference velocity, NED z (used only when reference = external)" causality="input" variability="continuous">
      <Real unit="m/s" min="-1e3" max="1e3" start="0"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="cmd.acc.x" valueReference="19" description="external reference acceleration, NED x (used only when reference = external)" causality="input" variability="continuous">
      <Real unit="m/s2" min="-1e4" max="1e4" start="0"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="cmd.acc.y" valueReference="20" description="external reference acceleration, NED y (used only when reference = external)" causality="input" variability="continuous">
      <Real unit="m/s2" min="-1e4" max="1e4" start="0"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="cmd.acc.z" valueReference="21" description="external reference acceleration, NED z (used only when reference = external)" causality="input" variability="continuous">
      <Real unit="m/s2" min="-1e4" max="1e4" start="0"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="cmd.yaw" valueReference="22" description="external reference yaw (used only when reference = external)" causality="input" variability="continuous">
      <Real unit="rad" min="-1e6" max="1e6" start="0"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="motor.thrust[1]" valueReference="23" description="motor 1 thrust after saturation" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="motor.thrust[2]" valueReference="24" description="motor 2 thrust after saturation" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="motor.thrust[3]" valueReference="25" description="motor 3 thrust after saturation" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="motor.thrust[4]" valueReference="26" description="motor 4 thrust after saturation" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="motor.requested[1]" valueReference="27" description="motor 1 thrust the mixer requests, before saturation" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="motor.requested[2]" valueReference="28" description="motor 2 thrust the mixer requests, before saturation" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="motor.requested[3]" valueReference="29" description="motor 3 thrust the mixer requests, before saturation" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="motor.requested[4]" valueReference="30" description="motor 4 thrust the mixer requests, before saturation" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="motor.command[1]" valueReference="31" description="motor 1 normalized motor command 0–1" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="motor.command[2]" valueReference="32" description="motor 2 normalized motor command 0–1" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="motor.command[3]" valueReference="33" description="motor 3 normalized motor command 0–1" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="motor.command[4]" valueReference="34" description="motor 4 normalized motor command 0–1" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="u.thrust" valueReference="35" description="collective thrust u1" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="u.moment.x" valueReference="36" description="body moment, FRD x" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="u.moment.y" valueReference="37" description="body moment, FRD y" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="u.moment.z" valueReference="38" description="body moment, FRD z" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="ref.pos.x" valueReference="39" description="reference-model position p_ref, NED x" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable name="ref.pos.y" valueReference="40" description="reference-model position p_ref, NED y" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable name="ref.pos.z" valueReference="41" description="reference-model position p_ref, NED z" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 43 -->
    <ScalarVariable name="ref.vel.x" valueReference="42" description="reference-model velocity v_ref, NED x" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- index 44 -->
    <ScalarVariable name="ref.vel.y" valueReference="43" description="reference-model velocity v_ref, NED y" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- index 45 -->
    <ScalarVariable name="ref.vel.z" valueReference="44" description="reference-model velocity v_ref, NED z" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- index 46 -->
    <ScalarVariable name="user.pos.x" valueReference="45" description="user trajectory position (mission sample or cmd.pos), NED x" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 47 -->
    <ScalarVariable name="user.pos.y" valueReference="46" description="user trajectory position (mission sample or cmd.pos), NED y" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 48 -->
    <ScalarVariable name="user.pos.z" valueReference="47" description="user trajectory position (mission sample or cmd.pos), NED z" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 49 -->
    <ScalarVariable name="user.vel.x" valueReference="48" description="user trajectory velocity (mission sample or cmd.vel), NED x" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- index 50 -->
    <ScalarVariable name="user.vel.y" valueReference="49" description="user trajectory velocity (mission sample or cmd.vel), NED y" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- index 51 -->
    <ScalarVariable name="user.vel.z" valueReference="50" description="user trajectory velocity (mission sample or cmd.vel), NED z" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- index 52 -->
    <ScalarVariable name="user.yaw" valueReference="51" description="user yaw reference" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 53 -->
    <ScalarVariable name="error.norm" valueReference="52" description="‖x − x_ref‖, x = [p; v]" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 54 -->
    <ScalarVariable name="error.user_norm" valueReference="53" description="‖[p; v] − [p_user; v_user]‖, the tracking error" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 55 -->
    <ScalarVariable name="funnel.weighted_error" valueReference="54" description="eᵀMe (0 without funnel)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 56 -->
    <ScalarVariable name="funnel.diameter" valueReference="55" description="funnel diameter η_max − η² (1 without funnel)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 57 -->
    <ScalarVariable name="funnel.eta" valueReference="56" description="η (0 without funnel)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 58 -->
    <ScalarVariable name="funnel.H" valueReference="57" description="funnel constraint H(t, e) of eq. (9), must stay &gt; 0 (1 without funnel)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 59 -->
    <ScalarVariable name="funnel.xi" valueReference="58" description="ξ of eq. (18) (0 without funnel)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 60 -->
    <ScalarVariable name="funnel.lambda_sat" valueReference="59" description="λ_sat of eq. (13) (0 without funnel)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 61 -->
    <ScalarVariable name="funnel.case" valueReference="60" description="η-law case: 0 inactive, 1..5 = (16a)..(16e)" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <!-- index 62 -->
    <ScalarVariable name="adapt.norm.Kx" valueReference="61" description="Frobenius norm of the outer-loop adaptive gain K̂x" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 63 -->
    <ScalarVariable name="adapt.norm.Kr" valueReference="62" description="Frobenius norm of the outer-loop adaptive gain K̂r" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 64 -->
    <ScalarVariable name="adapt.norm.Theta" valueReference="63" description="Frobenius norm of the outer-loop adaptive gain Θ̂" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 65 -->
    <ScalarVariable name="controller" valueReference="64" description="control law; when set it overrides the gains file's `controller` field" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="ControllerKind" start="1"/>
    </ScalarVariable>
    <!-- index 66 -->
    <ScalarVariable name="reference" valueReference="65" description="user trajectory source: the mission file, or the cmd.* inputs" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="ReferenceSource" start="1"/>
    </ScalarVariable>
    <!-- index 67 -->
    <ScalarVariable name="gains_file" valueReference="66" description="gains JSON file; empty = resources/gains/&lt;controller&gt;.json; relative paths are tried in the working directory, then in resources/" causality="parameter" variability="fixed" initial="exact">
      <String start=""/>
    </ScalarVariable>
    <!-- index 68 -->
    <ScalarVariable name="mission_file" valueReference="67" description="mission JSON file; empty = resources/missions/lemniscate.json; relative paths as for gains_file" causality="parameter" variability="fixed" initial="exact">
      <String start=""/>
    </ScalarVariable>
    <!-- index 69 -->
    <ScalarVariable name="funnel.eta_max" valueReference="68" description="η_max of the funnel H = η_max − η² − eᵀMe (eq. 9); overrides the gains file when set (start = the shipped funnel gains)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.45"/>
    </ScalarVariable>
    <!-- index 70 -->
    <ScalarVariable name="funnel.delta1" valueReference="69" description="δ1: lower bound η² ≥ δ1 (eq. 16c); overrides the gains file when set (start = the shipped funnel gains)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.1"/>
    </ScalarVariable>
    <!-- index 71 -->
    <ScalarVariable name="funnel.delta2" valueReference="70" description="δ2: near-boundary threshold H ≤ δ2 (eq. 16a); overrides the gains file when set (start = the shipped funnel gains)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.1"/>
    </ScalarVariable>
    <!-- index 72 -->
    <ScalarVariable name="funnel.delta3" valueReference="71" description="δ3: upper bound η² ≤ η_max − δ3 (eq. 16d); must exceed δ2 and e_min; overrides the gains file when set (start = the shipped funnel gains)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.15"/>
    </ScalarVariable>
    <!-- index 73 -->
    <ScalarVariable name="funnel.diameter0" valueReference="72" description="initial funnel diameter η_max − η(t0)², in [δ3, η_max − δ1]; overrides the gains file when set (start = the shipped funnel gains)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.25"/>
    </ScalarVariable>
    <!-- index 74 -->
    <ScalarVariable name="funnel.e_min" valueReference="73" description="e_min: η is frozen while ‖e‖ ≤ e_min (eq. 16e); overrides the gains file when set (start = the shipped funnel gains)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0001"/>
    </ScalarVariable>
    <!-- index 75 -->
    <ScalarVariable name="funnel.u_max" valueReference="74" description="u_max of ξ (eq. 18); overrides the gains file when set (start = the shipped funnel gains)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" start="45"/>
    </ScalarVariable>
    <!-- index 76 -->
    <ScalarVariable name="funnel.u_min" valueReference="75" description="u_min of ξ (eq. 18); overrides the gains file when set (start = the shipped funnel gains)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" start="2.4"/>
    </ScalarVariable>
    <!-- index 77 -->
    <ScalarVariable name="funnel.du_min" valueReference="76" description="Δu_min of ξ (eq. 18); overrides the gains file when set (start = the shipped funnel gains)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" start="1"/>
    </ScalarVariable>
    <!-- index 78 -->
    <ScalarVariable name="funnel.nu" valueReference="77" description="ν of λ_sat (eq. 13); must be &lt; λmin(Q); overrides the gains file when set (start = the shipped funnel gains)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <!-- index 79 -->
    <ScalarVariable name="vehicle.mass" valueReference="78" description="m̂, the vehicle mass the controller assumes; overrides the gains file when set (start = the shipped funnel gains)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="1.05748"/>
    </ScalarVariable>
    <!-- index 80 -->
    <ScalarVariable name="funnel.warn_on_violation" valueReference="79" description="true: a funnel violation (H ≤ 0) makes fmi2DoStep return fmi2Warning; false: it is logged as an event (logEvents) and the step returns fmi2OK, for masters that stop at the first warning" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 81 -->
    <ScalarVariable name="yaw_reference" valueReference="80" description="yaw reference: smooth (C², default) or tangent_step (the reference simulator's steps); when set it overrides the gains file's `yaw_reference` field" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="YawReference" start="1"/>
    </ScalarVariable>
    <!-- index 82 -->
    <ScalarVariable name="latency" valueReference="81" description="beyond the paper: the loop's latency, from the instant the measurement inputs were taken to the instant the thrust computed from them starts to act; &gt; 0 predicts the measurement over it (fmu/README.md, &quot;Latency compensation&quot;); 0 = the paper's controller" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0e0" max="5e-2" start="0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="24" dependencies=""/>
      <Unknown index="25" dependencies=""/>
      <Unknown index="26" dependencies=""/>
      <Unknown index="27" dependencies=""/>
      <Unknown index="28" dependencies=""/>
      <Unknown index="29" dependencies=""/>
      <Unknown index="30" dependencies=""/>
      <Unknown index="31" dependencies=""/>
      <Unknown index="32" dependencies=""/>
      <Unknown index="33" dependencies=""/>
      <Unknown index="34" dependencies=""/>
      <Unknown index="35" dependencies=""/>
      <Unknown index="36" dependencies=""/>
      <Unknown index="37" dependencies=""/>
      <Unknown index="38" dependencies=""/>
      <Unknown index="39" dependencies=""/>
      <Unknown index="40" dependencies=""/>
      <Unknown index="41" dependencies=""/>
      <Unknown index="42" dependencies=""/>
      <Unknown index="43" dependencies=""/>
      <Unknown index="44" dependencies=""/>
      <Unknown index="45" dependencies=""/>
      <Unknown index="46" dependencies=""/>
      <Unknown index="47" dependencies=""/>
      <Unknown index="48" dependencies=""/>
      <Unknown index="49" dependencies=""/>
      <Unknown index="50" dependencies=""/>
      <Unknown index="51" dependencies=""/>
      <Unknown index="52" dependencies=""/>
      <Unknown index="53" dependencies=""/>
      <Unknown index="54" dependencies=""/>
      <Unknown index="55" dependencies=""/>
      <Unknown index="56" dependencies=""/>
      <Unknown index="57" dependencies=""/>
      <Unknown index="58" dependencies=""/>
      <Unknown index="59" dependencies=""/>
      <Unknown index="60" dependencies=""/>
      <Unknown index="61" dependencies=""/>
      <Unknown index="62" dependencies=""/>
      <Unknown index="63" dependencies=""/>
      <Unknown index="64" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="24"/>
      <Unknown index="25"/>
      <Unknown index="26"/>
      <Unknown index="27"/>
      <Unknown index="28"/>
      <Unknown index="29"/>
      <Unknown index="30"/>
      <Unknown index="31"/>
      <Unknown index="32"/>
      <Unknown index="33"/>
      <Unknown index="34"/>
      <Unknown index="35"/>
      <Unknown index="36"/>
      <Unknown index="37"/>
      <Unknown index="38"/>
      <Unknown index="39"/>
      <Unknown index="40"/>
      <Unknown index="41"/>
      <Unknown index="42"/>
      <Unknown index="43"/>
      <Unknown index="44"/>
      <Unknown index="45"/>
      <Unknown index="46"/>
      <Unknown index="47"/>
      <Unknown index="48"/>
      <Unknown index="49"/>
      <Unknown index="50"/>
      <Unknown index="51"/>
      <Unknown index="52"/>
      <Unknown index="53"/>
      <Unknown index="54"/>
      <Unknown index="55"/>
      <Unknown index="56"/>
      <Unknown index="57"/>
      <Unknown index="58"/>
      <Unknown index="59"/>
      <Unknown index="60"/>
      <Unknown index="61"/>
      <Unknown index="62"/>
      <Unknown index="63"/>
      <Unknown index="64"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
