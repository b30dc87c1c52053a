<?xml version="1.0" encoding="UTF-8"?>
<!-- The PD law of tests/control/fmu/test_law.c as an FMU: inputs, the surface commands before and
     after saturation, its gains and the test switches as parameters, and the trim point ftcmc sets. -->
<fmiModelDescription fmiVersion="2.0" modelName="ftcmc_test_pd" guid="{5f0c9d3e-ftcmc-test-law}"
    generationTool="ftcmc test suite (hand-written C)" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="ftcmc_test_law" canHandleVariableCommunicationStepSize="true"/>
  <DefaultExperiment startTime="0" stepSize="0.005"/>
  <ModelVariables>
    <ScalarVariable name="p_m_rad_s" valueReference="0" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="q_m_rad_s" valueReference="1" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="r_m_rad_s" valueReference="2" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="phi_m_rad" valueReference="3" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="theta_m_rad" valueReference="4" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="psi_m_rad" valueReference="5" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="Va_m_m_s" valueReference="6" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="alpha_m_rad" valueReference="7" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="beta_m_rad" valueReference="8" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="phi_d_rad" valueReference="9" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="theta_d_rad" valueReference="10" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="psi_d_rad" valueReference="11" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="phi_dot_d_rad_s" valueReference="12" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="theta_dot_d_rad_s" valueReference="13" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="psi_dot_d_rad_s" valueReference="14" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="delta_e_cmd_rad" valueReference="20" causality="output" variability="discrete" initial="calculated"><Real unit="rad"/></ScalarVariable>
    <ScalarVariable name="delta_a_cmd_rad" valueReference="21" causality="output" variability="discrete" initial="calculated"><Real unit="rad"/></ScalarVariable>
    <ScalarVariable name="delta_r_cmd_rad" valueReference="22" causality="output" variability="discrete" initial="calculated"><Real unit="rad"/></ScalarVariable>
    <ScalarVariable name="delta_e_unsat_rad" valueReference="24" causality="output" variability="discrete" initial="calculated"><Real unit="rad"/></ScalarVariable>
    <ScalarVariable name="delta_a_unsat_rad" valueReference="25" causality="output" variability="discrete" initial="calculated"><Real unit="rad"/></ScalarVariable>
    <ScalarVariable name="delta_r_unsat_rad" valueReference="26" causality="output" variability="discrete" initial="calculated"><Real unit="rad"/></ScalarVariable>
    <ScalarVariable name="kp" valueReference="40" causality="parameter" variability="tunable" initial="exact"><Real start="100" unit="1/s2"/></ScalarVariable>
    <ScalarVariable name="kd" valueReference="41" causality="parameter" variability="tunable" initial="exact"><Real start="20" unit="1/s"/></ScalarVariable>
    <ScalarVariable name="error_at_s" valueReference="42" causality="parameter" variability="tunable" initial="exact"><Real start="-1" unit="s"/></ScalarVariable>
    <ScalarVariable name="crash_at_s" valueReference="43" causality="parameter" variability="tunable" initial="exact"><Real start="-1" unit="s"/></ScalarVariable>
    <ScalarVariable name="fatal_at_s" valueReference="47" causality="parameter" variability="tunable" initial="exact"><Real start="-1" unit="s"/></ScalarVariable>
    <ScalarVariable name="ftcmc_dt_s" valueReference="50" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="ftcmc_Va_trim_m_s" valueReference="51" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="ftcmc_alpha_trim_rad" valueReference="52" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="ftcmc_trim_delta_e_rad" valueReference="53" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="ftcmc_trim_delta_a_rad" valueReference="54" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="ftcmc_trim_delta_r_rad" valueReference="55" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="ftcmc_trim_throttle" valueReference="56" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="ftcmc_delta_e_max_rad" valueReference="57" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="ftcmc_delta_a_max_rad" valueReference="58" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="ftcmc_delta_r_max_rad" valueReference="59" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="ftcmc_G_11" valueReference="60" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="ftcmc_G_12" valueReference="61" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="ftcmc_G_13" valueReference="62" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="ftcmc_G_21" valueReference="63" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="ftcmc_G_22" valueReference="64" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="ftcmc_G_23" valueReference="65" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="ftcmc_G_31" valueReference="66" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="ftcmc_G_32" valueReference="67" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="ftcmc_G_33" valueReference="68" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="16"/>
      <Unknown index="17"/>
      <Unknown index="18"/>
      <Unknown index="19"/>
      <Unknown index="20"/>
      <Unknown index="21"/>
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
