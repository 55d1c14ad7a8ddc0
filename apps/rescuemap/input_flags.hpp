#pragma once
// Flags that say how to read a cloud whose file does not say it itself
// (--columns for .xyz/.txt, --bin-layout for .bin), shared by the subcommands that
// read clouds, and printing of the readers' warnings.

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "rescuemap/io/cloud_io.hpp"

namespace rescuemap::app {

struct InputFormatFlags {
  std::string columns;     // "x,y,z,nx,ny,nz"; empty = from the file
  std::string bin_layout;  // "x,y,z,intensity,ring[@STRIDE]"; empty = KITTI

  void add_to(CLI::App& app);
  // Fills ReadOptions::columns / bin_layout; throws InvalidArgument for a bad spec.
  void apply(ReadOptions& options) const;
};

// Prints each of the reader's warnings to stderr as "warning: ...".
void print_read_warnings(const ReadStats& stats);

}  // namespace rescuemap::app
