#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "io/journal.h"

using namespace ftcmc;

TEST(Journal, RoundTripAndTornTailIsDropped) {
  const std::string path = ::testing::TempDir() + "/t.journal";
  io::JournalHeader h{0x1234, "2026-12-12T00:00:00Z", 2, 3, 4};
  {
    io::JournalWriter w(path, h, false, 0);
    for (std::uint32_t k = 0; k < 3; ++k) {
      campaign::RunRecord r;
      r.run = k;
      r.variant = k % 2;
      r.status = static_cast<std::int32_t>(k);
      r.t_fail = 1.5 * k;
      r.reason = "because " + std::to_string(k);
      r.inputs = {0.1 * k, 2.0};
      r.metrics.fill(3.0 + k);
      r.samples = k;
      r.history.assign(k * 4, 0.5f);
      w.append(r);
    }
  }
  const io::JournalScan s = io::scan_journal(path);
  EXPECT_EQ(s.header.campaign_hash, 0x1234u);
  EXPECT_EQ(s.header.created, "2026-12-12T00:00:00Z");
  ASSERT_EQ(s.entries.size(), 3u);
  std::ifstream f(path, std::ios::binary);
  const campaign::RunRecord r2 = io::read_record(f, s.entries[2]);
  EXPECT_EQ(r2.run, 2u);
  EXPECT_EQ(r2.reason, "because 2");
  EXPECT_EQ(r2.inputs, (std::vector<double>{0.2, 2.0}));
  EXPECT_EQ(r2.metrics[5], 5.0);
  EXPECT_EQ(r2.history.size(), 8u);
  // Tear the last record (as a kill mid-write would): it fails its checksum and is dropped.
  std::filesystem::resize_file(path, std::filesystem::file_size(path) - 5);
  const io::JournalScan t = io::scan_journal(path);
  EXPECT_EQ(t.entries.size(), 2u);
  // Appending after a resume cuts the torn tail first.
  {
    io::JournalWriter w(path, h, true, t.valid_end);
    campaign::RunRecord r;
    r.run = 9;
    w.append(r);
  }
  const io::JournalScan u = io::scan_journal(path);
  ASSERT_EQ(u.entries.size(), 3u);
  EXPECT_EQ(u.entries[2].run, 9u);
}
