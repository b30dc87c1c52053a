#pragma once
// An FMI 2.0 co-simulation FMU loaded into this process: its modelDescription.xml read, its archive
// unpacked once into a private temporary folder (removed at exit and after SIGINT, SIGTERM, SIGHUP),
// its binary for this platform loaded once. Instances are made per run by the FMU law
// (control/fmu_law.h); this is the only file that sees pugixml and dlopen.
#include <cstdint>
#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "control/fmi2.h"

namespace ftcmc::control::fmu {

enum class Causality { Parameter, CalculatedParameter, Input, Output, Local, Independent, StructuralParameter };
enum class Variability { Constant, Fixed, Tunable, Discrete, Continuous };
enum class VarType { Real, Integer, Boolean, String, Enumeration };
const char* causality_name(Causality c);
const char* variability_name(Variability v);
const char* type_name(VarType t);

struct Variable {
  std::string name;
  fmi2ValueReference vr = 0;
  Causality causality = Causality::Local;
  Variability variability = Variability::Continuous;
  VarType type = VarType::Real;
  bool has_start = false;
  double start = 0;   ///< Real, Integer, Boolean and Enumeration starts as a number (a String's: 0)
  std::string unit;   ///< of a Real, as declared ("" if none)
  int line = 0;       ///< in modelDescription.xml
};

/// What modelDescription.xml declares that ftcmc uses.
struct Description {
  std::string fmi_version, model_name, guid, generation_tool, model_identifier;
  bool once_per_process = false;      ///< CoSimulation canBeInstantiatedOnlyOncePerProcess
  bool needs_execution_tool = false;  ///< CoSimulation needsExecutionTool
  std::vector<Variable> variables;
  const Variable* find(const std::string& name) const;
};

/// Parses the text of a modelDescription.xml; `where` names it in messages ("law.fmu:modelDescription.xml").
/// Throws InputError (where, line) for XML that does not parse, an FMI version other than 2.0, an
/// FMU without co-simulation, and a variable whose attributes the standard does not allow.
Description parse_description(const std::string& xml, const std::string& where);

/// The functions ftcmc calls, resolved from the FMU's binary.
struct Api {
  fmi2InstantiateTYPE* instantiate = nullptr;
  fmi2FreeInstanceTYPE* free_instance = nullptr;
  fmi2SetupExperimentTYPE* setup_experiment = nullptr;
  fmi2EnterInitializationModeTYPE* enter_initialization_mode = nullptr;
  fmi2ExitInitializationModeTYPE* exit_initialization_mode = nullptr;
  fmi2TerminateTYPE* terminate = nullptr;
  fmi2GetRealTYPE* get_real = nullptr;
  fmi2SetRealTYPE* set_real = nullptr;
  fmi2SetIntegerTYPE* set_integer = nullptr;
  fmi2SetBooleanTYPE* set_boolean = nullptr;
  fmi2DoStepTYPE* do_step = nullptr;
};

class Unit {
 public:
  /// The FMU at `path` (made absolute), loaded once per process: later calls with the same path get
  /// the same unit, whatever the file has become since. Throws InputError naming the .fmu (a damaged
  /// archive, no modelDescription.xml, no binary for linux64, a missing FMI function) or its
  /// modelDescription.xml (file, line, variable).
  static std::shared_ptr<const Unit> load(const std::string& path);
  /// The units loaded so far, for the units of the parameter keys (fmu.param.<name>).
  static std::vector<std::shared_ptr<const Unit>> loaded();
  ~Unit();

  const std::string& path() const { return path_; }
  const std::string& sha256() const { return sha256_; }
  const Description& description() const { return desc_; }
  const Api& api() const { return api_; }
  /// file:// URI of the unpacked resources folder, for fmi2Instantiate.
  const std::string& resource_uri() const { return resource_uri_; }
  /// Held by the instance of an FMU that can be instantiated only once per process.
  std::mutex& instance_mutex() const { return instance_m_; }
  /// Marks the unit unusable for the rest of the process (fmi2Fatal, or a crash of an FMU that
  /// allows one instance per process): later runs fail at once with this reason.
  void poison(const std::string& why) const;
  /// The reason it was poisoned, "" if it was not.
  std::string poisoned() const;
  /// The same as !poisoned().empty(), without the lock (checked before every call into the FMU).
  bool is_poisoned() const { return poisoned_flag_.load(std::memory_order_acquire); }

  Unit(const Unit&) = delete;
  Unit& operator=(const Unit&) = delete;

 private:
  Unit() = default;
  std::string path_, sha256_, dir_, resource_uri_;
  Description desc_;
  Api api_;
  void* handle_ = nullptr;
  struct Cleanup;
  std::unique_ptr<Cleanup> cleanup_;
  mutable std::mutex instance_m_;
  mutable std::mutex poison_m_;
  mutable std::string poison_;
  mutable std::atomic<bool> poisoned_flag_{false};
};

/// Calls f() with SIGSEGV, SIGBUS, SIGFPE and SIGILL raised by its code on this thread turned into
/// a return: true if f returned, false (and *signal set) if it faulted. The thread's floating-point
/// environment is restored after it either way. A fault outside such a call, and such a signal sent
/// by another process, keep the process's previous handling. What the faulting code left behind
/// (its memory, a lock it held) is not undone: see docs/controller.md.
bool call_guarded(void (*f)(void*), void* arg, int* signal);

}  // namespace ftcmc::control::fmu
