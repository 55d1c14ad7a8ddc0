#pragma once
// Numbers on the benchmarks' command lines. A value that is not a number, has
// trailing characters, or lies outside its range is refused with the allowed
// range and exit status 2, never read as 0 the way atoi() would.

#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <system_error>

namespace rescuemap::bench {

[[noreturn]] inline void usage_error(const std::string& message) {
  std::fprintf(stderr, "error: %s\n", message.c_str());
  std::exit(2);
}

// `text` as a T in [lo, hi]; `name` is what the error calls it.
template <typename T>
T parse_number(const char* text, const char* name, T lo, T hi) {
  T value{};
  const char* end = text + std::strlen(text);
  const auto [stop, ec] = std::from_chars(text, end, value);
  if (text == end || ec != std::errc() || stop != end)
    usage_error(std::string(name) + " = '" + text + "' is not a number");
  if (!(value >= lo && value <= hi))
    usage_error(std::string(name) + " = " + text + " is out of range [" + std::to_string(lo) + ", " +
                std::to_string(hi) + "]");
  return value;
}

// A benchmark's main: runs `run` and turns an exception (bad data path, unreadable
// file) into "error: ..." and exit status 2.
template <typename Run>
int guarded_main(int argc, char** argv, Run&& run) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
}

// Positional argument argv[index] as a T in [lo, hi], or `fallback` when absent.
template <typename T>
T positional(int argc, char** argv, int index, const char* name, T fallback, T lo, T hi) {
  return argc > index ? parse_number<T>(argv[index], name, lo, hi) : fallback;
}

}  // namespace rescuemap::bench
