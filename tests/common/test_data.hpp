#pragma once
// Access to the real third-party scans in ../shared/data (never copied into the
// repository). In CI (CI=true) a missing folder is a failure; elsewhere the test
// is skipped with a clear message.

#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

namespace rescuemap::testing {

inline std::filesystem::path data_dir() { return std::filesystem::path(RESCUEMAP_DATA_DIR); }

inline bool in_ci() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && std::string(ci) == "true";
}

}  // namespace rescuemap::testing

// Use at the top of a TEST body: REQUIRE_DATA("3dtk_dat/scan000.3d");
#define REQUIRE_DATA(relative)                                                                   \
  do {                                                                                           \
    const auto rm_path_ = ::rescuemap::testing::data_dir() / (relative);                        \
    if (!std::filesystem::exists(rm_path_)) {                                                    \
      if (::rescuemap::testing::in_ci()) FAIL() << "CI=true but test data missing: " << rm_path_; \
      GTEST_SKIP() << "test data not found (expected ../shared/data beside the repo): " << rm_path_; \
    }                                                                                            \
  } while (0)
