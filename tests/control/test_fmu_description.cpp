#include "control/fmu.h"

#include <gtest/gtest.h>

#include <set>

#include "control/fmu_law.h"
#include "util/error.h"

namespace ftcmc::control::fmu {
namespace {

std::string describe(const std::string& root_attrs, const std::string& body, const std::string& cs = "<CoSimulation modelIdentifier=\"law\"/>") {
  return "<?xml version=\"1.0\"?>\n<fmiModelDescription " + root_attrs + ">\n  " + cs + "\n  <ModelVariables>\n" + body +
         "  </ModelVariables>\n</fmiModelDescription>\n";
}
const std::string kRoot = "fmiVersion=\"2.0\" modelName=\"m\" guid=\"{g}\" generationTool=\"tool 1\"";

// The message of the InputError parse_description throws, "" if none.
std::string refusal(const std::string& xml) {
  try {
    (void)parse_description(xml, "law.fmu:modelDescription.xml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(FmuDescription, ReadsTheVariablesWithTheStandardsDefaults) {
  const Description d = parse_description(
      describe(kRoot,
               "    <ScalarVariable name=\"u\" valueReference=\"7\" causality=\"input\"><Real start=\"0.5\" unit=\"rad\"/></ScalarVariable>\n"
               "    <ScalarVariable name=\"k\" valueReference=\"8\" causality=\"parameter\" variability=\"tunable\"><Integer start=\"3\"/></ScalarVariable>\n"
               "    <ScalarVariable name=\"on\" valueReference=\"9\" causality=\"parameter\" variability=\"fixed\"><Boolean start=\"true\"/></ScalarVariable>\n"
               "    <ScalarVariable name=\"x\" valueReference=\"4294967295\"><Real/></ScalarVariable>\n",
               "<CoSimulation modelIdentifier=\"law\" canBeInstantiatedOnlyOncePerProcess=\"true\"/>"),
      "w");
  EXPECT_EQ(d.model_name, "m");
  EXPECT_EQ(d.guid, "{g}");
  EXPECT_EQ(d.generation_tool, "tool 1");
  EXPECT_EQ(d.model_identifier, "law");
  EXPECT_TRUE(d.once_per_process);
  ASSERT_EQ(d.variables.size(), 4u);
  const Variable* u = d.find("u");
  ASSERT_NE(u, nullptr);
  EXPECT_EQ(u->vr, 7u);
  EXPECT_EQ(u->causality, Causality::Input);
  EXPECT_EQ(u->variability, Variability::Continuous);  // the default
  EXPECT_TRUE(u->has_start);
  EXPECT_EQ(u->start, 0.5);
  EXPECT_EQ(u->unit, "rad");
  EXPECT_EQ(u->line, 5);  // after the declaration, the root, CoSimulation and ModelVariables
  EXPECT_EQ(d.find("k")->type, VarType::Integer);
  EXPECT_EQ(d.find("on")->start, 1);
  EXPECT_EQ(d.find("x")->causality, Causality::Local);  // the default
  EXPECT_EQ(d.find("x")->vr, 4294967295u);
}

TEST(FmuDescription, RefusesWhatTheStandardOrFtcmcDoesNotAllowWithItsLine) {
  const std::string v = "    <ScalarVariable name=\"u\" valueReference=\"1\" causality=\"input\"><Real/></ScalarVariable>\n";
  EXPECT_NE(refusal(describe("fmiVersion=\"3.0\" guid=\"{g}\"", v)).find("ftcmc flies FMI 2.0"), std::string::npos);
  EXPECT_NE(refusal(describe("fmiVersion=\"2.0\"", v)).find("guid"), std::string::npos);
  EXPECT_NE(refusal(describe(kRoot, v, "<ModelExchange modelIdentifier=\"law\"/>")).find("model-exchange"), std::string::npos);
  EXPECT_NE(refusal(describe(kRoot, v, "<CoSimulation modelIdentifier=\"../x\"/>")).find("modelIdentifier"), std::string::npos);
  const std::string bad_causality =
      refusal(describe(kRoot, "    <ScalarVariable name=\"u\" valueReference=\"1\" causality=\"inbound\"><Real/></ScalarVariable>\n"));
  EXPECT_NE(bad_causality.find("law.fmu:modelDescription.xml:5"), std::string::npos) << bad_causality;
  EXPECT_NE(bad_causality.find("'inbound'"), std::string::npos);
  EXPECT_NE(refusal(describe(kRoot, "    <ScalarVariable name=\"u\" valueReference=\"-1\"><Real/></ScalarVariable>\n")).find("valueReference"),
            std::string::npos);
  EXPECT_NE(refusal(describe(kRoot, "    <ScalarVariable name=\"u\" valueReference=\"1\"/>\n")).find("no type element"), std::string::npos);
  EXPECT_NE(refusal(describe(kRoot, v + v)).find("declared twice (line 5)"), std::string::npos);
  EXPECT_NE(refusal(describe(kRoot, "    <ScalarVariable name=\"u\" valueReference=\"1\"><Real start=\"fast\"/></ScalarVariable>\n")).find("not a number"),
            std::string::npos);
  EXPECT_NE(refusal("<fmiModelDescription fmiVersion=\"2.0\"").find("not well-formed XML"), std::string::npos);
  EXPECT_NE(refusal("<other/>").find("fmiModelDescription"), std::string::npos);
}

TEST(FmuDescription, ParameterKeysAreIniKeys) {
  EXPECT_EQ(fmu_param_key("Kp"), "fmu.param.Kp");
  EXPECT_EQ(fmu_param_key("Ctrl.K[1,2]"), "fmu.param.Ctrl.K_1_2_");
  EXPECT_EQ(fmu_param_key("a b-c_d"), "fmu.param.a_b-c_d");
}

// The contract's names are unique across its three tables (a mapping names one signal).
TEST(FmuDescription, TheSignalNamesAreUnique) {
  std::set<std::string> seen;
  std::size_t n = 0;
  for (const auto* t : {&fmu_inputs(), &fmu_outputs(), &fmu_context_parameters()})
    for (const auto& s : *t) seen.insert(s.name), ++n;
  EXPECT_EQ(seen.size(), n);
  EXPECT_EQ(fmu_inputs().size(), 15u);
  EXPECT_EQ(std::string(fmu_outputs()[0].name), "delta_e_cmd_rad");
}

}  // namespace
}  // namespace ftcmc::control::fmu
