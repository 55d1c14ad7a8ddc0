#pragma once
// Shared helpers of the command-line tests: a scratch directory that cleans up after
// itself, whole-file reads, and one way to run the built `rescuemap` binary
// (RESCUEMAP_EXE, set by tests/CMakeLists.txt) with its exit code, stdout and stderr.

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "common/temp_dir.hpp"

namespace rescuemap::testing {

using CliTempDir = TempDir;

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

struct CliRun {
  int code = -1;  // exit status; -1 if the process did not exit normally
  std::string out, err;
};

// Runs `rescuemap ARGS` (ARGS is passed to the shell as written) with stdout and
// stderr captured in files inside `dir`.
inline CliRun run_rescuemap(const CliTempDir& dir, const std::string& args) {
  const std::filesystem::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  const std::string cmd = std::string("'") + RESCUEMAP_EXE + "' " + args + " >'" + out.string() + "' 2>'" +
                          err.string() + "'";
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

}  // namespace rescuemap::testing
