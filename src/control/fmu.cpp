#include "control/fmu.h"

#include <dlfcn.h>
#include <fenv.h>
#if defined(__x86_64__)
#include <xmmintrin.h>
#endif
#include <setjmp.h>
#include <signal.h>
#include <unistd.h>

#include <pugixml.hpp>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <climits>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <unordered_map>
#include <sstream>

#include "io/ini.h"
#include "io/paths.h"
#include "io/sha256.h"
#include "io/zip_archive.h"
#include "util/error.h"

namespace ftcmc::control::fmu {

namespace fs = std::filesystem;

const char* causality_name(Causality c) {
  static const char* n[] = {"parameter", "calculatedParameter", "input", "output", "local", "independent", "structuralParameter"};
  return n[static_cast<int>(c)];
}
const char* variability_name(Variability v) {
  static const char* n[] = {"constant", "fixed", "tunable", "discrete", "continuous"};
  return n[static_cast<int>(v)];
}
const char* type_name(VarType t) {
  static const char* n[] = {"Real", "Integer", "Boolean", "String", "Enumeration"};
  return n[static_cast<int>(t)];
}

const Variable* Description::find(const std::string& name) const {
  for (const auto& v : variables)
    if (v.name == name) return &v;
  return nullptr;
}

// ---- modelDescription.xml -------------------------------------------------------------------------

namespace {

// Lines of a text by offset: the newlines' offsets found once, each lookup a binary search (a
// description of 10^5 variables is read in one pass, not one per variable).
class Lines {
 public:
  explicit Lines(const std::string& text) {
    for (std::size_t i = 0; i < text.size(); ++i)
      if (text[i] == '\n') newlines_.push_back(static_cast<std::ptrdiff_t>(i));
  }
  int at(std::ptrdiff_t offset) const {
    if (offset < 0) return 0;
    return 1 + static_cast<int>(std::lower_bound(newlines_.begin(), newlines_.end(), offset) - newlines_.begin());
  }

 private:
  std::vector<std::ptrdiff_t> newlines_;
};

template <class E, std::size_t N>
E word(const char* text, const char* const (&names)[N], E fallback, bool* ok) {
  if (!text || !*text) return fallback;
  for (std::size_t i = 0; i < N; ++i)
    if (std::string(text) == names[i]) return static_cast<E>(i);
  *ok = false;
  return fallback;
}

}  // namespace

Description parse_description(const std::string& xml, const std::string& where) {
  pugi::xml_document doc;
  const Lines lines(xml);
  const pugi::xml_parse_result pr = doc.load_buffer(xml.data(), xml.size());
  if (!pr) throw InputError(where, lines.at(pr.offset), "", std::string("is not well-formed XML: ") + pr.description());
  auto fail = [&](const pugi::xml_node& n, const std::string& key, const std::string& msg) -> InputError {
    return InputError(where, lines.at(n.offset_debug()), key, msg);
  };
  const pugi::xml_node root = doc.child("fmiModelDescription");
  if (!root) throw InputError(where, 1, "", "has no fmiModelDescription element: not an FMU's description");
  Description d;
  d.fmi_version = root.attribute("fmiVersion").as_string();
  if (d.fmi_version != "2.0") {
    throw fail(root, "fmiVersion",
               "is '" + escaped_excerpt(d.fmi_version) + "': ftcmc flies FMI 2.0 co-simulation FMUs (export FMI 2.0 from your tool; docs/controller.md)");
  }
  d.model_name = root.attribute("modelName").as_string();
  d.guid = root.attribute("guid").as_string();
  d.generation_tool = root.attribute("generationTool").as_string();
  if (d.guid.empty()) throw fail(root, "guid", "is missing: the standard requires it (fmi2Instantiate checks it)");
  const pugi::xml_node cs = root.child("CoSimulation");
  if (!cs) {
    throw fail(root, "CoSimulation",
               std::string(root.child("ModelExchange") ? "this is a model-exchange FMU; " : "") +
                   "ftcmc flies co-simulation FMUs: export the law as an FMI 2.0 co-simulation FMU");
  }
  d.model_identifier = cs.attribute("modelIdentifier").as_string();
  if (d.model_identifier.empty() || d.model_identifier.find('/') != std::string::npos || d.model_identifier.find("..") != std::string::npos)
    throw fail(cs, "modelIdentifier", "is missing or not a file name");
  d.once_per_process = cs.attribute("canBeInstantiatedOnlyOncePerProcess").as_bool(false);
  d.needs_execution_tool = cs.attribute("needsExecutionTool").as_bool(false);

  static const char* const causalities[] = {"parameter", "calculatedParameter", "input", "output", "local", "independent", "structuralParameter"};
  static const char* const variabilities[] = {"constant", "fixed", "tunable", "discrete", "continuous"};
  static const char* const types[] = {"Real", "Integer", "Boolean", "String", "Enumeration"};
  std::unordered_map<std::string, int> line_of;  // of each name declared so far
  for (const pugi::xml_node sv : root.child("ModelVariables").children("ScalarVariable")) {
    Variable v;
    v.name = sv.attribute("name").as_string();
    v.line = lines.at(sv.offset_debug());
    if (v.name.empty()) throw fail(sv, "name", "a ScalarVariable without a name");
    const pugi::xml_attribute vr = sv.attribute("valueReference");
    const std::optional<long long> vrn = io::parse_integer(vr.as_string());
    if (!vr || !vrn || *vrn < 0 || *vrn > UINT_MAX) throw fail(sv, v.name, "has no valueReference in [0, 4294967295]");
    v.vr = static_cast<fmi2ValueReference>(*vrn);
    bool ok = true;
    v.causality = word(sv.attribute("causality").value(), causalities, Causality::Local, &ok);
    if (!ok) throw fail(sv, v.name, std::string("has causality '") + sv.attribute("causality").value() + "', which FMI 2.0 does not define");
    v.variability = word(sv.attribute("variability").value(), variabilities, Variability::Continuous, &ok);
    if (!ok) throw fail(sv, v.name, std::string("has variability '") + sv.attribute("variability").value() + "', which FMI 2.0 does not define");
    pugi::xml_node type;
    for (const pugi::xml_node c : sv.children()) {
      if (c.type() != pugi::node_element) continue;
      v.type = word(c.name(), types, VarType::Real, &ok);
      if (ok) {
        type = c;
        break;
      }
      ok = true;
    }
    if (!type) throw fail(sv, v.name, "has no type element (Real, Integer, Boolean, String or Enumeration)");
    if (const pugi::xml_attribute s = type.attribute("start")) {
      v.has_start = true;
      const std::string t = s.as_string();
      if (v.type == VarType::String) {
        // held as the text the FMU starts with; no number
      } else if (v.type == VarType::Boolean) {
        if (t != "true" && t != "false" && t != "1" && t != "0") throw fail(sv, v.name, "has a Boolean start '" + escaped_excerpt(t) + "'");
        v.start = (t == "true" || t == "1") ? 1 : 0;
      } else {
        char* end = nullptr;
        v.start = std::strtod(t.c_str(), &end);
        if (t.empty() || *end != '\0') throw fail(sv, v.name, "has a start '" + escaped_excerpt(t) + "' that is not a number");
      }
    }
    v.unit = type.attribute("unit").as_string();
    if (const auto [it, fresh] = line_of.emplace(v.name, v.line); !fresh)
      throw fail(sv, v.name, "is declared twice (line " + std::to_string(it->second) + ")");
    d.variables.push_back(std::move(v));
  }
  return d;
}

// ---- the unit ---------------------------------------------------------------------------------------

struct Unit::Cleanup {
  std::string dir;
  std::unique_ptr<io::CleanupOnSignal> on_signal;
  ~Cleanup() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

Unit::~Unit() = default;  // the binary stays mapped: an FMU's own atexit handlers may still run

namespace {
std::mutex g_units_m;
std::map<std::string, std::shared_ptr<const Unit>>& units() {
  static std::map<std::string, std::shared_ptr<const Unit>> m;
  return m;
}

std::string file_uri(const std::string& abs_path) {
  static const char* hex = "0123456789ABCDEF";
  std::string u = "file://";
  for (unsigned char c : abs_path) {
    if (std::isalnum(c) || c == '/' || c == '-' || c == '_' || c == '.' || c == '~') u += static_cast<char>(c);
    else u += '%', u += hex[c >> 4], u += hex[c & 15];
  }
  return u;
}
}  // namespace

void Unit::poison(const std::string& why) const {
  const std::lock_guard<std::mutex> l(poison_m_);
  if (poison_.empty()) poison_ = why;
  poisoned_flag_.store(true, std::memory_order_release);
}

std::string Unit::poisoned() const {
  const std::lock_guard<std::mutex> l(poison_m_);
  return poison_;
}

std::vector<std::shared_ptr<const Unit>> Unit::loaded() {
  const std::lock_guard<std::mutex> l(g_units_m);
  std::vector<std::shared_ptr<const Unit>> out;
  for (const auto& [p, u] : units()) out.push_back(u);
  return out;
}

std::shared_ptr<const Unit> Unit::load(const std::string& path) {
  std::error_code ec;
  const std::string abs = fs::absolute(path, ec).lexically_normal().string();
  const std::lock_guard<std::mutex> l(g_units_m);
  if (const auto it = units().find(abs); it != units().end()) return it->second;
  if (!fs::is_regular_file(abs, ec)) throw InputError(path, 0, "", "no such FMU file");

  std::shared_ptr<Unit> u(new Unit);
  u->path_ = abs;
  // Read once: what is hashed is what is unpacked, whatever happens to the file meanwhile.
  std::string bytes;
  {
    std::ifstream in(abs, std::ios::binary);
    std::ostringstream all;
    all << in.rdbuf();
    if (!in && !in.eof()) throw IoError("cannot read " + abs);
    bytes = all.str();
  }
  u->sha256_ = io::sha256_hex(bytes);
  u->cleanup_ = std::make_unique<Cleanup>();
  u->dir_ = io::make_private_temp_folder("ftcmc-fmu-");
  u->cleanup_->dir = u->dir_;
  u->cleanup_->on_signal = std::make_unique<io::CleanupOnSignal>(u->dir_, io::CleanupOnSignal::Kind::Tree);
  io::extract_zip_bytes(path, bytes, u->dir_);

  const std::string md = u->dir_ + "/modelDescription.xml";
  std::ifstream in(md, std::ios::binary);
  if (!in) throw InputError(path, 0, "", "has no modelDescription.xml at the root of its archive: not an FMU");
  std::ostringstream text;
  text << in.rdbuf();
  u->desc_ = parse_description(text.str(), path + ":modelDescription.xml");

  const std::string so = u->dir_ + "/binaries/linux64/" + u->desc_.model_identifier + ".so";
  if (!fs::is_regular_file(so, ec)) {
    std::string has;
    for (const auto& e : fs::directory_iterator(u->dir_ + "/binaries", ec)) has += (has.empty() ? "" : ", ") + e.path().filename().string();
    throw InputError(path, 0, "", "has no binary for this platform (binaries/linux64/" + u->desc_.model_identifier + ".so); " +
                                      (has.empty() ? "it has no binaries at all (a source-only FMU is not compiled by ftcmc)" : "it has binaries for: " + has) +
                                      ". Export it on Linux x86-64, or compile its sources there");
  }
  if (u->desc_.needs_execution_tool)
    throw InputError(path + ":modelDescription.xml", 0, "needsExecutionTool",
                     "is true: this FMU calls back into the tool that exported it (a tool-coupling FMU), which this machine does not run");
  // A library built with -ffast-math sets flush-to-zero when it loads (crtfastmath.o): the thread's
  // floating-point environment is put back, so the plant computes as it would without the FMU.
  fenv_t fp;
  ::fegetenv(&fp);
  ::dlerror();
  u->handle_ = ::dlopen(so.c_str(), RTLD_NOW | RTLD_LOCAL);
  ::fesetenv(&fp);
  if (!u->handle_) throw InputError(path, 0, "", std::string("its binary does not load: ") + ::dlerror());
  auto sym = [&](auto& fn, const char* name) {
    fn = reinterpret_cast<std::remove_reference_t<decltype(fn)>>(::dlsym(u->handle_, name));
    if (!fn) {
      ::dlclose(u->handle_);
      u->handle_ = nullptr;
      throw InputError(path, 0, "", std::string("its binary lacks the FMI 2.0 function ") + name);
    }
  };
  Api& a = u->api_;
  sym(a.instantiate, "fmi2Instantiate");
  sym(a.free_instance, "fmi2FreeInstance");
  sym(a.setup_experiment, "fmi2SetupExperiment");
  sym(a.enter_initialization_mode, "fmi2EnterInitializationMode");
  sym(a.exit_initialization_mode, "fmi2ExitInitializationMode");
  sym(a.terminate, "fmi2Terminate");
  sym(a.get_real, "fmi2GetReal");
  sym(a.set_real, "fmi2SetReal");
  sym(a.set_integer, "fmi2SetInteger");
  sym(a.set_boolean, "fmi2SetBoolean");
  sym(a.do_step, "fmi2DoStep");
  u->resource_uri_ = file_uri(u->dir_ + "/resources");
  units()[abs] = u;
  return u;
}

// ---- faults inside the FMU's code -----------------------------------------------------------------

namespace {
// Rounding, flush-to-zero and the exception masks of the thread's double arithmetic: MXCSR on
// x86-64 (two instructions, cheap enough per control period), else the whole fenv.
struct FpControl {
#if defined(__x86_64__)
  unsigned csr;
  static FpControl get() { return {_mm_getcsr()}; }
  void set() const {
    if (_mm_getcsr() != csr) _mm_setcsr(csr);
  }
#else
  fenv_t env;
  static FpControl get() {
    FpControl f;
    ::fegetenv(&f.env);
    return f;
  }
  void set() const { ::fesetenv(&env); }
#endif
};

struct Guard {
  sigjmp_buf jb;
  volatile sig_atomic_t sig = 0;
};
thread_local Guard* t_guard = nullptr;
constexpr int kFaultSignals[] = {SIGSEGV, SIGBUS, SIGFPE, SIGILL};
struct sigaction g_previous[sizeof kFaultSignals / sizeof kFaultSignals[0]];
std::once_flag g_installed;

extern "C" void on_fault(int sig, siginfo_t* info, void*) {
  // A fault of the FMU's own code on this thread (not a signal another process sent: si_code > 0).
  if (Guard* g = t_guard; g && info && info->si_code > 0) {
    g->sig = sig;
    t_guard = nullptr;
    siglongjmp(g->jb, 1);
  }
  // Otherwise the handling the process had: on the faulting instruction run again, or raised again.
  for (std::size_t i = 0; i < sizeof kFaultSignals / sizeof kFaultSignals[0]; ++i)
    if (kFaultSignals[i] == sig) ::sigaction(sig, &g_previous[i], nullptr);
  if (!info || info->si_code <= 0) ::raise(sig);
}

void install_fault_handlers() {
  for (std::size_t i = 0; i < sizeof kFaultSignals / sizeof kFaultSignals[0]; ++i) {
    struct sigaction a {};
    a.sa_sigaction = on_fault;
    // SA_NODEFER: the handler leaves by siglongjmp without restoring a mask, so the signal must not
    // be blocked in it (sigsetjmp(jb, 0) saves no mask: a system call per guarded call saved).
    a.sa_flags = SA_SIGINFO | SA_NODEFER;
    sigemptyset(&a.sa_mask);
    ::sigaction(kFaultSignals[i], &a, &g_previous[i]);
  }
}
}  // namespace

bool call_guarded(void (*f)(void*), void* arg, int* signal) {
  std::call_once(g_installed, install_fault_handlers);
  Guard g;
  Guard* const outer = t_guard;
  // The floating-point control state as the plant needs it, whatever the FMU's code leaves.
  const FpControl fp = FpControl::get();
  if (sigsetjmp(g.jb, 0) != 0) {
    t_guard = outer;
    fp.set();
    *signal = g.sig;
    return false;
  }
  t_guard = &g;
  struct Restore {
    Guard* outer;
    const FpControl& fp;
    ~Restore() {
      t_guard = outer;
      fp.set();
    }
  } restore{outer, fp};  // also when f throws
  f(arg);
  return true;
}

}  // namespace ftcmc::control::fmu
