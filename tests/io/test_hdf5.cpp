#include <gtest/gtest.h>

#include <filesystem>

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
