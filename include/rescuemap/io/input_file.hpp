#pragma once
// Opening an input file safely. Every reader of the program (clouds, poses,
// trajectories, raw logs, dumps, profiles) checks its input with
// require_regular_file() first: a FIFO would block open() until a writer comes,
// and a device (/dev/zero, /dev/urandom) never ends, so both are refused before
// anything is opened (docs/io.md, "Hostile and real-world input").

#include <filesystem>
#include <string>

namespace rescuemap {

// Throws ParseError (no position; exit 2 in the CLI) unless `path`, after following
// symlinks, is a regular file; the message says what it is instead (a directory,
// a FIFO, a character device, ...).
void require_regular_file(const std::filesystem::path& path);

// require_regular_file(), then the whole file into memory. Throws ParseError if it
// cannot be opened or read.
std::string read_input_file(const std::filesystem::path& path);

}  // namespace rescuemap
