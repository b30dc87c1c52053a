#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "util/error.h"

#include "io/hdf5_file.h"

using namespace ftcmc::io;

TEST(Hdf5, WriteReadAndAtomicCommit) {
  const std::string path = ::testing::TempDir() + "/t_hdf5.h5";
  std::filesystem::remove(path);
  {
    H5Writer w(path);
    w.dataset("/timeseries/x", {1.0, 2.0, 3.5}, "m", "a distance");
    w.attribute("/", "note", std::string("hello"));
    EXPECT_FALSE(std::filesystem::exists(path));  // not visible before commit
    w.commit();
  }
  ASSERT_TRUE(std::filesystem::exists(path));
  EXPECT_EQ(h5_read_dataset(path, "/timeseries/x"), (std::vector<double>{1.0, 2.0, 3.5}));
  EXPECT_EQ(h5_read_string_attribute(path, "/timeseries/x", "units"), "m");
  EXPECT_EQ(h5_read_string_attribute(path, "/timeseries/x", "long_name"), "a distance");
  EXPECT_EQ(h5_read_string_attribute(path, "/", "note"), "hello");
}

TEST(Hdf5, UncommittedFileLeavesNothing) {
  const std::string path = ::testing::TempDir() + "/t_hdf5_abandoned.h5";
  std::filesystem::remove(path);
  {
    H5Writer w(path);
    w.dataset("/a", {1.0}, "1", "one");
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  for (const auto& e : std::filesystem::directory_iterator(::testing::TempDir()))
    EXPECT_EQ(e.path().filename().string().find("t_hdf5_abandoned.h5.tmp"), std::string::npos);
}

TEST(Hdf5, TheReaderNamesWhatIsWrongInsteadOfReadingIt) {
  const std::string dir = ::testing::TempDir();
  const std::string good = dir + "/t_reader.h5";
  {
    H5Writer w(good);
    w.dataset("/a", {1.0, 2.5}, "1", "floats");
    w.dataset_int("/i", {1, 2, 3}, "1", "ints");
    w.dataset_strings("/s", {"x", "yy"}, "strings");
    w.dataset_2d("/m", {1, 2, 3, 4, 5, 6}, 2, 3, "1", "matrix");
    w.attribute("/", "note", std::string("hello"));
    w.attribute("/", "num", 2.5);
    w.commit();
  }
  const H5Reader r(good);
  EXPECT_EQ(r.ints("/i"), (std::vector<std::int64_t>{1, 2, 3}));
  EXPECT_EQ(r.strings("/s"), (std::vector<std::string>{"x", "yy"}));
  EXPECT_EQ(r.read_strings("/s", 1, 1), (std::vector<std::string>{"yy"}));
  EXPECT_EQ(r.shape2("/m"), (std::pair<std::size_t, std::size_t>{2, 3}));
  EXPECT_THROW(r.ints("/a"), ftcmc::InputError);       // a float column is not read as int
  EXPECT_THROW(r.doubles("/m"), ftcmc::InputError);    // wrong rank
  EXPECT_THROW(r.doubles("/s"), ftcmc::InputError);    // wrong class
  EXPECT_THROW(r.doubles("/nope/x"), ftcmc::InputError);
  EXPECT_FALSE(r.has("/nope/x"));
  EXPECT_THROW(r.attribute("/", "num"), ftcmc::InputError);  // not a string
  EXPECT_FALSE(r.attribute_if("/", "absent").has_value());
  std::vector<double> v(3);
  EXPECT_THROW(r.read_doubles("/a", 1, 2, v.data()), ftcmc::InputError);  // past the end
  // Not HDF5, truncated, missing, a folder: each said as such.
  const std::string text = dir + "/t_reader.txt", cut = dir + "/t_reader_cut.h5";
  std::ofstream(text) << "plain text";
  std::filesystem::copy_file(good, cut, std::filesystem::copy_options::overwrite_existing);
  std::filesystem::resize_file(cut, 600);
  auto message = [](const std::string& p) {
    try {
      H5Reader x(p);
    } catch (const ftcmc::InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message(text).find("not an HDF5 file"), std::string::npos);
  EXPECT_NE(message(cut).find("truncated"), std::string::npos) << message(cut);
  EXPECT_NE(message(dir + "/t_none.h5").find("no such file"), std::string::npos);
  EXPECT_NE(message(dir).find("not a regular file"), std::string::npos);
}

#include "io/chunk_codec.h"

TEST(Hdf5, RowsEncodedOutsideHdf5ReadBackThroughItsFilters) {
  // Chunks encoded by ChunkEncoder and written as they are must read back through HDF5's own shuffle
  // and deflate filters as the values encoded, at every level; and they come back out unchanged.
  const std::string path = ::testing::TempDir() + "/t_chunks.h5";
  std::vector<float> a(37), b(37);
  for (int i = 0; i < 37; ++i) a[i] = 0.25f * i - 3, b[i] = i < 20 ? std::sin(0.1f * i) : NAN;
  for (int level : {0, 1, 6, kSzip}) {
    {
      H5Writer w(path);
      auto t = w.table("/t", 37, "1", "encoded rows", level, 1);
      ChunkEncoder enc(level);
      std::vector<char> chunk;
      enc.encode(a.data(), a.size(), chunk);
      t.append_encoded_row(chunk);
      enc.encode(b.data(), b.size(), chunk);
      t.append_encoded_row(chunk);
      t.close();
      w.commit();
    }
    const H5Reader r(path);
    EXPECT_EQ(r.shape2("/t"), (std::pair<std::size_t, std::size_t>{2, 37}));
    EXPECT_TRUE(r.has_row_chunks("/t", level));
    EXPECT_EQ(r.row_codec("/t"), std::optional<int>(level));
    EXPECT_FALSE(r.has_row_chunks("/t", level == 1 ? 6 : 1));
    if (level != kSzip) {
      EXPECT_FALSE(r.has_row_chunks("/t", kSzip));
    }
    std::vector<float> row(37);
    r.read_row("/t", 1, 37, row.data());
    for (int i = 0; i < 37; ++i) EXPECT_TRUE(row[i] == b[i] || (std::isnan(row[i]) && std::isnan(b[i]))) << level << " " << i;
    std::vector<char> raw;
    r.read_encoded_row("/t", 0, 4096, raw);
    std::vector<float> back(37);
    ASSERT_TRUE(decode_chunk(raw.data(), raw.size(), level, 37, back.data()));
    EXPECT_EQ(back, a);
    EXPECT_THROW(r.read_encoded_row("/t", 0, 4, raw), ftcmc::InputError);  // larger than allowed
  }
}

TEST(Hdf5, SzipChunksAreTheBytesOfHdf5sOwnFilter) {
  // The SZIP parameters and stream ChunkEncoder makes must be those HDF5's filter makes from
  // H5Pset_szip and its set-local callback, at widths of one block, inside and above one scanline
  // (2048 values at 16 per block); and a chunk SZIP grows (random bits, or one block), which HDF5's encoder
  // would store unfiltered, must still read back through HDF5's decoder.
  const std::string path = ::testing::TempDir() + "/t_szip.h5";
  std::uint64_t bits = 0x9e3779b97f4a7c15ull;
  for (std::size_t n : {16, 37, 1201, 5000}) {
    std::vector<float> smooth(n), noise(n);
    for (std::size_t i = 0; i < n; ++i) {
      smooth[i] = i < n * 3 / 4 ? std::sin(0.01f * static_cast<float>(i)) : NAN;
      bits = bits * 6364136223846793005ull + 1442695040888963407ull;
      const auto word = static_cast<std::uint32_t>(bits >> 32) & 0xbf7fffffu;  // finite: no all-ones exponent
      std::memcpy(&noise[i], &word, 4);
    }
    std::vector<char> ours, theirs, grown;
    ChunkEncoder enc(kSzip);
    enc.encode(smooth.data(), n, ours);
    enc.encode(noise.data(), n, grown);
    {
      H5Writer w(path);
      auto t = w.table("/filtered", n, "1", "through HDF5's filter", kSzip, 1);
      t.append_rows(smooth.data(), 1);
      t.close();
      auto u = w.table("/direct", n, "1", "encoded outside", kSzip, 1);
      u.append_encoded_row(grown);
      u.close();
      w.commit();
    }
    const H5Reader r(path);
    EXPECT_TRUE(r.has_row_chunks("/filtered", kSzip)) << n;  // HDF5's parameters are szip_params(n)
    if (n > 16) {  // one block does not shrink: HDF5 stores it unfiltered
      r.read_encoded_row("/filtered", 0, max_encoded_bytes(n), theirs);
      EXPECT_EQ(ours, theirs) << n;
      EXPECT_LT(ours.size(), 4 * n) << n;
    }
    std::vector<float> back(n);
    r.read_row("/direct", 0, n, back.data());
    EXPECT_EQ(0, std::memcmp(back.data(), noise.data(), 4 * n)) << n;
    EXPECT_LE(grown.size(), max_encoded_bytes(n)) << n;
    ASSERT_TRUE(decode_chunk(grown.data(), grown.size(), kSzip, n, back.data()));
    EXPECT_EQ(0, std::memcmp(back.data(), noise.data(), 4 * n)) << n;
    EXPECT_FALSE(decode_chunk(grown.data(), grown.size(), kSzip, n + 1, back.data()));  // another size word
  }
  std::vector<char> out;
  std::vector<float> short_row(kSzipPixelsPerBlock - 1, 1.0f);
  EXPECT_THROW(ChunkEncoder(kSzip).encode(short_row.data(), short_row.size(), out), std::invalid_argument);  // under a block
  EXPECT_THROW(ChunkEncoder(10), std::invalid_argument);
  EXPECT_THROW(ChunkEncoder(-2), std::invalid_argument);
  EXPECT_EQ(codec_name(kSzip), "szip");
  EXPECT_EQ(codec_name(1), "deflate 1");
}
