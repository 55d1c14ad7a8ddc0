#include "input_flags.hpp"

#include <cstdio>

#include <fmt/core.h>

#include "rescuemap/core/error.hpp"

namespace rescuemap::app {

void InputFormatFlags::add_to(CLI::App& app) {
  app.add_option("--columns", columns,
                 "Columns of .xyz/.txt clouds, comma-separated: x y z, nx ny nz, intensity, anything else (r g b _) "
                 "read past, e.g. x,y,z,nx,ny,nz; default: from a header line naming them, else by count "
                 "(3 xyz, 4 xyz+intensity, 6 decided by the values with a warning)");
  app.add_option("--bin-layout", bin_layout,
                 "Record of .bin clouds: float32 field names in order, optional @STRIDE in bytes, e.g. "
                 "x,y,z,intensity,ring (nuScenes) or x,y,z,r,g,b (ScanNet-style); default x,y,z,intensity (KITTI)");
}

void InputFormatFlags::apply(ReadOptions& o) const {
  if (!columns.empty()) {
    o.columns.clear();
    std::string cur;
    for (char c : columns + ",") {
      if (c == ',' || c == ' ') {
        if (!cur.empty()) o.columns.push_back(cur);
        cur.clear();
      } else {
        cur += c;
      }
    }
    if (o.columns.size() < 3) throw InvalidArgument("--columns '" + columns + "' names fewer than 3 columns");
  }
  if (!bin_layout.empty()) o.bin_layout = BinLayout::parse(bin_layout);
}

void print_read_warnings(const ReadStats& stats) {
  for (const std::string& w : stats.warnings) fmt::print(stderr, "warning: {}\n", w);
}

}  // namespace rescuemap::app
