#pragma once
// Atomic file replacement for every writer of the program (clouds, trajectories,
// reports, CSV logs, pictures): a run that is interrupted or fails half-way never
// leaves a half-written file under the final name.

#include <filesystem>
#include <string_view>

namespace rescuemap {

// Writes `data` to a temporary file beside `path`, flushes it to disk (fsync) and
// renames it over `path`. On any failure the temporary file is removed and IoError
// (rescuemap/io/io_error.hpp) is thrown, so an existing `path` is either replaced
// whole or left untouched.
void write_file_atomic(const std::filesystem::path& path, std::string_view data);

}  // namespace rescuemap
