// The journal reader: any bytes are scanned without a crash; every record the scan calls intact
// reads back, fits the header's layout, and lies inside the file.
#include <cstdlib>
#include <filesystem>

#include "fuzz_common.h"
#include "store/journal.h"

// With FTCMC_FUZZ_WRITE_SEEDS=DIR, writes seed journals (empty, small, with histories, torn) to DIR
// and exits: the corpus starts from real journals of this build.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const char* dir = std::getenv("FTCMC_FUZZ_WRITE_SEEDS");
  if (!dir) return 0;
  ftcmc::campaign::JournalHeader h;
  h.campaign_hash = 42;
  h.schema_hash = ftcmc::campaign::record_schema_hash();
  h.created = "2026-12-12T00:00:00Z";
  h.dims = 2;
  h.variants = 2;
  h.channels = 3;
  h.run_end = 8;
  h.history_width = 4;
  for (int n : {0, 1, 3, 6}) {
    const std::string p = std::string(dir) + "/journal-" + std::to_string(n);
    ftcmc::campaign::JournalWriter w(p, h, false, 0);
    for (int k = 0; k < n; ++k) {
      ftcmc::campaign::RunRecord r;
      r.run = static_cast<std::uint32_t>(k);
      r.variant = static_cast<std::uint32_t>(k % 2);
      r.status = k % 3;
      r.reason = k % 3 ? "attitude error" : "";
      r.inputs = {0.25 * k, -1.0};
      r.metrics.fill(0.5 * k);
      r.samples = static_cast<std::uint32_t>(k % 3);
      if (r.samples > 0) r.chunks.assign(3, std::vector<char>(4 + k, 'x'));
      w.append(r);
    }
  }
  std::exit(0);
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = ftcmc::fuzz::scratch(".journal");
  ftcmc::fuzz::write_file(path, data, size);
  ftcmc::fuzz::expect_clean([&] {
    const auto scan = ftcmc::campaign::scan_journal(path);
    if (scan.empty) return;
    if (scan.valid_end > size) std::abort();
    ftcmc::campaign::JournalReader reader(path, scan.header);
    std::uint64_t prev_end = 0;
    for (const auto& e : scan.entries) {
      if (e.offset < prev_end || e.offset + e.length > size) std::abort();
      prev_end = e.offset + e.length;
      const auto r = reader.read(e);
      if (r.run != e.run || r.variant != e.variant || r.inputs.size() != scan.header.dims ||
          (r.samples > 0 ? r.chunks.size() != scan.header.channels : !r.chunks.empty()) || r.samples > scan.header.history_width)
        std::abort();
    }
  });
  std::filesystem::remove(path);
  return 0;
}
