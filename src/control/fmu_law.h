#pragma once
// The law "fmu": an FMI 2.0 co-simulation FMU flown as the control law, exchanged by variable name
// with the loop (docs/controller.md, "Your law from Simulink (or any FMI tool)"). Each run makes its
// own instance: fmi2Instantiate, its parameters set, fmi2SetupExperiment, initialisation mode, then
// per control period the inputs set, fmi2DoStep(t, period) and the outputs read; the outputs apply
// over [t, t + period], as a C++ law's do. Any status but fmi2OK, and a fault inside the FMU's code,
// ends that run as solver_failure with the FMU's logged message.
#include <string>
#include <vector>

#include "control/controller.h"

namespace ftcmc::control {

/// One signal of the contract: its default FMU variable name (renamed by fmu.map.<name>), its units.
struct FmuSignal {
  const char* name;
  const char* units;
  const char* meaning;
};
/// What ftcmc sets each period (FMU inputs), what it reads (outputs: the first three are required),
/// and what it sets once per run if the FMU declares them as parameters (the trim and the period).
const std::vector<FmuSignal>& fmu_inputs();
const std::vector<FmuSignal>& fmu_outputs();
const std::vector<FmuSignal>& fmu_context_parameters();

/// The values of fmu_context_parameters() for a run's context, in their order (also what a Python
/// law is given).
std::vector<double> context_parameter_values(const ControllerContext& ctx);

/// The scenario key of an FMU parameter: "fmu.param." and its name, each character other than a
/// letter, digit, '_', '-' or '.' replaced by '_'.
std::string fmu_param_key(const std::string& variable_name);

/// The registry entry of "fmu" (in the process's registry from the start).
ControllerInfo fmu_law_info();

}  // namespace ftcmc::control
