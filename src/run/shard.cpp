#include "run/shard.h"

#include <cstdio>

#include "io/ini.h"
#include "util/error.h"

namespace ftcmc::campaign {

namespace {

[[noreturn]] void bad(const std::string& what) { throw InputError("", 0, "--shard", what); }

int whole(const std::string& text, const std::string& what, long long lo, long long hi) {
  const auto v = io::parse_integer(text);
  if (!v || *v < lo || *v > hi) bad(what + " '" + escaped_excerpt(text) + "' is not a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return static_cast<int>(*v);
}

constexpr int kMaxShards = 1000000;

}  // namespace

ShardChoice parse_shard(const std::string& text, FunctionRef<const char*(const char*)> env) {
  ShardChoice s;
  const auto slash = text.find('/');
  const std::string head = text.substr(0, slash);
  const bool has_count = slash != std::string::npos;
  const int given = has_count ? whole(text.substr(slash + 1), "the count", 1, kMaxShards) : 0;
  if (head != "auto") {
    if (!has_count) bad("expected I/N, auto or auto/N, got '" + escaped_excerpt(text) + "'");
    s.index = whole(head, "the index", 0, kMaxShards);
    s.count = given;
    s.source = "--shard";
  } else {
    auto get = [&](const char* name) -> std::string {
      const char* v = env(name);
      return v ? v : "";
    };
    auto use = [&](const char* iname, const std::string& ival, const char* cname, const std::string& cval) {
      s.source = iname;
      s.index = whole(ival, std::string("$") + iname, 0, kMaxShards);
      if (!cval.empty()) {
        const int c = whole(cval, std::string("$") + cname, 1, kMaxShards);
        if (has_count && c != given) bad(std::string("$") + cname + " = " + cval + " but --shard auto/" + std::to_string(given));
        s.count = c;
      } else if (has_count) {
        s.count = given;
      } else {
        bad(std::string("$") + iname + " gives the index but nothing gives the count: use --shard auto/N");
      }
    };
    if (get("FTCMC_SHARD_INDEX").empty() && !get("FTCMC_SHARD_COUNT").empty())
      bad("$FTCMC_SHARD_COUNT is set but $FTCMC_SHARD_INDEX is not: set both");
    if (!get("FTCMC_SHARD_INDEX").empty()) {
      use("FTCMC_SHARD_INDEX", get("FTCMC_SHARD_INDEX"), "FTCMC_SHARD_COUNT", get("FTCMC_SHARD_COUNT"));
    } else if (!get("SLURM_ARRAY_TASK_ID").empty()) {
      const int id = whole(get("SLURM_ARRAY_TASK_ID"), "$SLURM_ARRAY_TASK_ID", 0, kMaxShards);
      s.source = "SLURM_ARRAY_TASK_ID";
      // An MPI launch inside an array task gives every rank the task's index: they would all fly one
      // shard, so say what to do rather than guess which variable was meant.
      for (const char* size : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"}) {
        const auto n = io::parse_integer(get(size));
        if (n && *n > 1)
          bad(std::string("both $SLURM_ARRAY_TASK_ID and $") + size + " = " + get(size) +
              " are set: an array task launching several ranks would fly one shard in each; set FTCMC_SHARD_INDEX and "
              "FTCMC_SHARD_COUNT for each rank, or give --shard I/N");
      }
      if (has_count) {  // absolute: resubmitting one index of an array numbered 0..N-1 keeps it
        s.index = id, s.count = given;
      } else {
        const int lo = whole(get("SLURM_ARRAY_TASK_MIN"), "$SLURM_ARRAY_TASK_MIN", 0, kMaxShards);
        const std::string step_text = get("SLURM_ARRAY_TASK_STEP");
        const int step = step_text.empty() ? 1 : whole(step_text, "$SLURM_ARRAY_TASK_STEP", 1, kMaxShards);
        s.count = whole(get("SLURM_ARRAY_TASK_COUNT"), "$SLURM_ARRAY_TASK_COUNT", 1, kMaxShards);
        if (id < lo) bad("$SLURM_ARRAY_TASK_ID = " + std::to_string(id) + " is below $SLURM_ARRAY_TASK_MIN = " + std::to_string(lo));
        if ((id - lo) % step != 0)
          bad("$SLURM_ARRAY_TASK_ID = " + std::to_string(id) + " is not on the array's step: MIN " + std::to_string(lo) + ", STEP " +
              std::to_string(step));
        // The index is the task's place in MIN, MIN + STEP, ..., which only a regular array has: one
        // given as a list (--array=1,4,9) is refused, not numbered by guess.
        const std::string max_text = get("SLURM_ARRAY_TASK_MAX");
        if (!max_text.empty()) {
          const int hi = whole(max_text, "$SLURM_ARRAY_TASK_MAX", 0, kMaxShards);
          if (id > hi) bad("$SLURM_ARRAY_TASK_ID = " + std::to_string(id) + " is above $SLURM_ARRAY_TASK_MAX = " + std::to_string(hi));
          if ((hi - lo) % step != 0 || (hi - lo) / step + 1 != s.count)
            bad("the array is not MIN..MAX:STEP with COUNT tasks ($SLURM_ARRAY_TASK_MIN " + std::to_string(lo) + ", MAX " + std::to_string(hi) +
                ", STEP " + std::to_string(step) + ", COUNT " + std::to_string(s.count) +
                "): number it 0..N-1 (--array=0-" + std::to_string(s.count - 1) + ") and give --shard auto/N");
        }
        s.index = (id - lo) / step;
      }
    } else if (!get("OMPI_COMM_WORLD_RANK").empty()) {
      use("OMPI_COMM_WORLD_RANK", get("OMPI_COMM_WORLD_RANK"), "OMPI_COMM_WORLD_SIZE", get("OMPI_COMM_WORLD_SIZE"));
    } else if (!get("PMI_RANK").empty()) {
      use("PMI_RANK", get("PMI_RANK"), "PMI_SIZE", get("PMI_SIZE"));
    } else if (!get("PMIX_RANK").empty()) {
      use("PMIX_RANK", get("PMIX_RANK"), "", "");
    } else if (!get("SLURM_PROCID").empty()) {
      use("SLURM_PROCID", get("SLURM_PROCID"), "SLURM_NTASKS", get("SLURM_NTASKS"));
    } else if (!get("AWS_BATCH_JOB_ARRAY_INDEX").empty()) {
      use("AWS_BATCH_JOB_ARRAY_INDEX", get("AWS_BATCH_JOB_ARRAY_INDEX"), "", "");
    } else if (!get("JOB_COMPLETION_INDEX").empty()) {
      use("JOB_COMPLETION_INDEX", get("JOB_COMPLETION_INDEX"), "", "");
    } else {
      bad("auto found no shard index in the environment: none of FTCMC_SHARD_INDEX, SLURM_ARRAY_TASK_ID, "
          "OMPI_COMM_WORLD_RANK, PMI_RANK, PMIX_RANK, SLURM_PROCID, AWS_BATCH_JOB_ARRAY_INDEX, JOB_COMPLETION_INDEX is set; "
          "give --shard I/N");
    }
  }
  if (s.index >= s.count)
    bad("index " + std::to_string(s.index) + " (from " + s.source + ") is outside 0.." + std::to_string(s.count - 1) +
        (s.source == "SLURM_ARRAY_TASK_ID" ? "; with auto/N number the array from 0 (--array=0-" + std::to_string(s.count - 1) + ")" : ""));
  return s;
}

RunRange shard_range(long runs, const ShardChoice& s) {
  if (s.count > runs) bad(std::to_string(s.count) + " shards for " + std::to_string(runs) + " runs: a shard would be empty");
  RunRange r;
  r.begin = static_cast<long>(static_cast<long long>(s.index) * runs / s.count);
  r.end = static_cast<long>(static_cast<long long>(s.index + 1) * runs / s.count);
  r.shard = s.index;
  r.shards = s.count;
  return r;
}

std::string shard_path(const std::string& pattern, const ShardChoice& s) {
  const int width = static_cast<int>(std::to_string(std::max(s.count - 1, 0)).size());
  char idx[16];
  std::snprintf(idx, sizeof idx, "%0*d", width, s.index);
  std::string out = pattern;
  for (std::size_t at; (at = out.find("{shard}")) != std::string::npos;) out.replace(at, 7, idx);
  return out;
}

}  // namespace ftcmc::campaign
