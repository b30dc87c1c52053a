// The journal: records round-trip; a torn tail (kill mid-write) is dropped; a damaged record in the
// middle is skipped by resynchronising on the next intact frame, whatever byte is hit; an empty or
// half-written header holds nothing.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "store/journal.h"
#include "util/error.h"
#include "util/rng.h"

using namespace ftcmc;

namespace {

campaign::JournalHeader header() {
  campaign::JournalHeader h;
  h.campaign_hash = 0x1234;
  h.schema_hash = campaign::record_schema_hash();
  h.created = "2026-12-12T00:00:00Z";
  h.dims = 2;
  h.variants = 3;
  h.channels = 4;
  h.run_begin = 0;
  h.run_end = 1000;
  h.history_width = 8;
  return h;
}

campaign::RunRecord record(std::uint32_t k) {
  campaign::RunRecord r;
  r.run = k;
  r.variant = k % 3;
  r.status = static_cast<std::int32_t>(k % 7);
  r.t_fail = 1.5 * k;
  r.reason = "because " + std::to_string(k);
  r.inputs = {0.1 * k, 2.0};
  r.metrics.fill(3.0 + k);
  r.samples = k % 5;
  if (r.samples > 0) r.chunks.assign(4, std::vector<char>(5 + k % 3, static_cast<char>('a' + k % 26)));
  return r;
}

std::string write_journal(const std::string& name, std::uint32_t n) {
  const std::string path = ::testing::TempDir() + "/" + name;
  campaign::JournalWriter w(path, header(), false, 0);
  for (std::uint32_t k = 0; k < n; ++k) w.append(record(k));
  return path;
}

std::set<std::uint32_t> runs_of(const campaign::JournalScan& s) {
  std::set<std::uint32_t> r;
  for (const auto& e : s.entries) r.insert(e.run);
  return r;
}

}  // namespace

TEST(Journal, RoundTripAndTornTailIsDropped) {
  const std::string path = write_journal("t.journal", 3);
  const campaign::JournalScan s = campaign::scan_journal(path);
  EXPECT_FALSE(s.empty);
  EXPECT_EQ(s.header.campaign_hash, 0x1234u);
  EXPECT_EQ(s.header.created, "2026-12-12T00:00:00Z");
  EXPECT_EQ(s.header.run_end, 1000u);
  ASSERT_EQ(s.entries.size(), 3u);
  campaign::JournalReader rd(path, s.header);
  const campaign::RunRecord r2 = rd.read(s.entries[2]);
  EXPECT_EQ(r2.run, 2u);
  EXPECT_EQ(r2.reason, "because 2");
  EXPECT_EQ(r2.inputs, (std::vector<double>{0.2, 2.0}));
  EXPECT_EQ(r2.metrics[5], 5.0);
  ASSERT_EQ(r2.chunks.size(), 4u);
  EXPECT_EQ(r2.chunks[3], std::vector<char>(7, 'c'));
  // Tear the last record (as a kill mid-write would): it fails its checksum and is dropped.
  std::filesystem::resize_file(path, std::filesystem::file_size(path) - 5);
  const campaign::JournalScan t = campaign::scan_journal(path);
  EXPECT_EQ(t.entries.size(), 2u);
  EXPECT_GT(t.torn_tail, 0u);
  EXPECT_TRUE(t.damaged.empty());
  // Appending after a resume cuts the torn tail first.
  {
    campaign::JournalWriter w(path, header(), true, t.valid_end);
    w.append(record(9));
  }
  const campaign::JournalScan u = campaign::scan_journal(path);
  ASSERT_EQ(u.entries.size(), 3u);
  EXPECT_EQ(u.entries[2].run, 9u);
  EXPECT_EQ(u.torn_tail, 0u);
}

TEST(Journal, OneFlippedByteLosesOnlyItsOwnRecordWhereverItIs) {
  // Every intact record survives a damaged one: a flip at any offset past the header costs at most
  // the record it lands in (the frame, the length field, the payload or the checksum).
  const std::uint32_t n = 102;
  const std::string path = write_journal("flip.journal", n);
  const auto size = std::filesystem::file_size(path);
  std::vector<char> bytes(size);
  std::ifstream(path, std::ios::binary).read(bytes.data(), static_cast<std::streamsize>(size));
  const campaign::JournalScan clean = campaign::scan_journal(path);
  ASSERT_EQ(clean.entries.size(), n);
  const std::uint64_t first = clean.entries[0].offset - 8;
  Rng rng(11, 0, "flip");
  std::vector<std::uint64_t> offsets{first, first + 4, first + 100, size - 1};
  for (int i = 0; i < 60; ++i) offsets.push_back(first + rng.next() % (size - first));
  for (std::uint64_t off : offsets) {
    std::vector<char> b = bytes;
    b[off] = static_cast<char>(b[off] ^ (1 << (rng.next() % 8)));
    std::ofstream(path, std::ios::binary | std::ios::trunc).write(b.data(), static_cast<std::streamsize>(b.size()));
    const campaign::JournalScan s = campaign::scan_journal(path);
    EXPECT_GE(s.entries.size(), n - 1) << "flip at " << off;
    EXPECT_EQ(runs_of(s).size(), s.entries.size());
    // The lost record is the one that holds the flipped byte.
    std::uint32_t hit = n;
    for (std::uint32_t k = 0; k < n; ++k)
      if (off >= clean.entries[k].offset - 8 && off < clean.entries[k].offset + clean.entries[k].length + 8) hit = k;
    for (std::uint32_t k = 0; k < n; ++k) {
      if (k == hit) continue;
      EXPECT_TRUE(runs_of(s).count(k)) << "run " << k << " lost by a flip at " << off;
    }
    // Every kept record still reads back as written.
    campaign::JournalReader rd(path, s.header);
    for (const auto& e : s.entries) EXPECT_EQ(rd.read(e).reason, "because " + std::to_string(e.run));
  }
}

TEST(Journal, EmptyOrHalfWrittenHeaderHoldsNothingAndAForeignFileIsRefused) {
  const std::string path = ::testing::TempDir() + "/empty.journal";
  std::ofstream(path, std::ios::trunc).close();
  EXPECT_TRUE(campaign::scan_journal(path).empty);
  const std::string full = write_journal("hdr.journal", 0);
  const auto size = std::filesystem::file_size(full);
  for (std::uintmax_t cut : {std::uintmax_t{5}, std::uintmax_t{12}, size - 1}) {
    std::filesystem::copy_file(full, path, std::filesystem::copy_options::overwrite_existing);
    std::filesystem::resize_file(path, cut);
    EXPECT_TRUE(campaign::scan_journal(path).empty) << cut;
  }
  std::ofstream(path, std::ios::trunc) << "not a journal at all, just some text";
  EXPECT_THROW(campaign::scan_journal(path), InputError);
  // A damaged header cannot say whose journal it is: refused, never guessed.
  std::filesystem::copy_file(full, path, std::filesystem::copy_options::overwrite_existing);
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(14);
    f.put('\x7f');
  }
  EXPECT_THROW(campaign::scan_journal(path), InputError);
}

TEST(Journal, RecordsOutsideTheHeaderLayoutAreDamage) {
  // A record whose fields do not fit the header (a run past run_end, a variant past the count, a
  // history of the wrong size) is not intact, even with a valid checksum.
  const std::string path = ::testing::TempDir() + "/layout.journal";
  {
    campaign::JournalWriter w(path, header(), false, 0);
    w.append(record(1));
    campaign::RunRecord bad = record(2);
    bad.run = 5000;
    w.append(bad);
    bad = record(3);
    bad.inputs.push_back(1);
    w.append(bad);
    bad = record(4);
    bad.status = 99;
    w.append(bad);
    w.append(record(5));
  }
  const campaign::JournalScan s = campaign::scan_journal(path);
  EXPECT_EQ(runs_of(s), (std::set<std::uint32_t>{1, 5}));
}

#include "store/output.h"

TEST(Journal, TheStreamGivesRecordsInOrderWhateverTheirOrderInTheFile) {
  // Shuffled records, a duplicate and gaps, read through windows from 1 record (a pass per record)
  // to more than the journal holds (one pass): always every (run, variant) once, in order.
  const std::string path = ::testing::TempDir() + "/shuffled.journal";
  campaign::JournalHeader h = header();
  h.variants = 3;
  h.run_end = 60;
  std::vector<std::uint32_t> order;
  for (std::uint32_t k = 0; k < 60; ++k)
    if (k % 7 != 3) order.push_back(k);  // gaps
  Rng rng(4, 0, "shuffle");
  for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.next() % i]);
  {
    campaign::JournalWriter w(path, h, false, 0);
    for (std::uint32_t k : order)
      for (std::uint32_t v = 0; v < 3; ++v) {
        campaign::RunRecord r = record(k);
        r.variant = v;
        w.append(r);
      }
    campaign::RunRecord dup = record(order[5]);
    dup.variant = 1;
    dup.reason = "the second copy";
    w.append(dup);
  }
  for (std::size_t window : {std::size_t{1}, std::size_t{7}, std::size_t{1000}}) {
    campaign::JournalStream s(path, h, window);
    EXPECT_EQ(s.size(), order.size() * 3);
    std::vector<campaign::RunRecord> block, all;
    while (s.next(10, block)) all.insert(all.end(), block.begin(), block.end());
    ASSERT_EQ(all.size(), order.size() * 3) << window;
    for (std::size_t i = 1; i < all.size(); ++i)
      EXPECT_LT(all[i - 1].run * 3 + all[i - 1].variant, all[i].run * 3 + all[i].variant) << window;
    for (const auto& r : all) EXPECT_EQ(r.reason, "because " + std::to_string(r.run));  // the first copy
  }
}
