#include "io/sha256.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace ftcmc::io {
namespace {

// FIPS 180-4's examples (NIST, "SHA-256 example values") and the empty message.
TEST(Sha256, MatchesTheStandardsExamples) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(sha256_hex(std::string(1000000, 'a')), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, AFileHashesAsItsBytesInAnyPieces) {
  std::string text;
  for (int i = 0; i < 100000; ++i) text += static_cast<char>(i * 7 + (i >> 8));
  const std::string path = (std::filesystem::temp_directory_path() / "ftcmc_sha256_test.bin").string();
  {
    std::ofstream out(path, std::ios::binary);
    out << text;
  }
  EXPECT_EQ(sha256_file_hex(path), sha256_hex(text));
  Sha256 pieces;
  for (std::size_t i = 0; i < text.size(); i += 63) pieces.update(text.data() + i, std::min<std::size_t>(63, text.size() - i));
  const auto d = pieces.finish();
  char hex[65];
  for (int i = 0; i < 32; ++i) std::snprintf(hex + 2 * i, 3, "%02x", d[static_cast<std::size_t>(i)]);
  EXPECT_EQ(std::string(hex), sha256_hex(text));
  std::filesystem::remove(path);
  EXPECT_THROW(sha256_file_hex(path), std::exception);
}

}  // namespace
}  // namespace ftcmc::io
