// base/env.hpp and the file helpers of base/atomic_file.hpp.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <unistd.h>

#include "base/atomic_file.hpp"
#include "base/env.hpp"

namespace sf {
namespace {

namespace fs = std::filesystem;

TEST(EnvFlag, OnForAnyValueButEmptyAndZero) {
  constexpr const char* kName = "SCANFORGE_TEST_ENV_FLAG";
  ::unsetenv(kName);
  EXPECT_FALSE(env_flag(kName));
  for (const char* off : {"", "0"}) {
    ::setenv(kName, off, 1);
    EXPECT_FALSE(env_flag(kName)) << "'" << off << "'";
  }
  for (const char* on : {"1", "yes", "00"}) {
    ::setenv(kName, on, 1);
    EXPECT_TRUE(env_flag(kName)) << "'" << on << "'";
  }
  ::unsetenv(kName);
}

TEST(EnvInteger, ANonNegativeDecimalOrTheFallback) {
  constexpr const char* kName = "SCANFORGE_TEST_ENV_INTEGER";
  ::unsetenv(kName);
  EXPECT_EQ(env_integer(kName, 30), 30);
  ::setenv(kName, "250", 1);
  EXPECT_EQ(env_integer(kName, 30), 250);
  for (const char* bad : {"", "-5", "12ms", "x"}) {
    ::setenv(kName, bad, 1);
    EXPECT_EQ(env_integer(kName, 30), 30) << "'" << bad << "'";
  }
  ::unsetenv(kName);
}

TEST(PartialPath, TheExtensionStaysLast) {
  EXPECT_EQ(partial_path("scan.ply"), "scan.partial.ply");
  EXPECT_EQ(partial_path("out/take.oni"), "out/take.partial.oni");
  EXPECT_EQ(partial_path("dump"), "dump.partial");
}

TEST(CreateOutputDirectory, MakesMissingParentsAndNamesWhatIsInTheWay) {
  const fs::path dir = fs::temp_directory_path() / ("scanforge-base-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  EXPECT_TRUE(create_output_directory((dir / "a/b").string(), "--mesh-dir"));
  EXPECT_TRUE(fs::is_directory(dir / "a/b"));
  EXPECT_TRUE(create_output_directory((dir / "a/b").string(), "--mesh-dir")) << "an existing one is fine";
  std::ofstream(dir / "file") << "x";
  const Status s = create_output_directory((dir / "file").string(), "--mesh-dir");
  EXPECT_EQ(s.code(), StatusCode::io_error);
  EXPECT_EQ(s.message().rfind("cannot create --mesh-dir '" + (dir / "file").string() + "': ", 0), 0u) << s.message();
  fs::remove_all(dir);
}

}  // namespace
}  // namespace sf
