#pragma once
// Shared helpers for the I/O tests: the per-test temporary directory
// (common/temp_dir.hpp) and helpers to write small files and to expect a ParseError at a position.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include <Eigen/Geometry>

#include "common/temp_dir.hpp"
#include "rescuemap/core/error.hpp"

namespace rescuemap::testing {

inline std::filesystem::path write_text(const std::filesystem::path& p, const std::string& content) {
  std::FILE* f = std::fopen(p.c_str(), "wb");
  if (f != nullptr) {
    std::fwrite(content.data(), 1, content.size(), f);
    std::fclose(f);
  }
  return p;
}

inline std::string read_all(const std::filesystem::path& p) {
  std::string s(std::filesystem::file_size(p), '\0');
  std::FILE* f = std::fopen(p.c_str(), "rb");
  if (f == nullptr) return {};
  s.resize(std::fread(s.data(), 1, s.size(), f));
  std::fclose(f);
  return s;
}

// Largest absolute difference between two poses' 4x4 matrices (a plain loop: GCC 12 warns
// falsely inside its AVX-512 headers on Eigen's 4x4 isApprox).
inline double pose_diff(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  double m = 0;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m = std::max(m, std::abs(a.matrix()(r, c) - b.matrix()(r, c)));
  return m;
}

// Runs f and checks that it throws a ParseError at (where, position) whose message names `file`.
inline void expect_parse_error(const std::function<void()>& f, ParseError::Where where, std::size_t position,
                               const std::string& file, const std::string& what_contains = "") {
  try {
    f();
    ADD_FAILURE() << "expected ParseError";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.where(), where) << e.what();
    EXPECT_EQ(e.position(), position) << e.what();
    EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
    if (!what_contains.empty()) {
      EXPECT_NE(std::string(e.what()).find(what_contains), std::string::npos) << e.what();
    }
  }
}

}  // namespace rescuemap::testing
