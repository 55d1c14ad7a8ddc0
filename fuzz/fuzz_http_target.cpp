// libFuzzer target for the server's request-target decoder (issue 15): every
// byte string must be refused or decoded to a path that starts with '/', and
// the traversal check must never follow a ".." segment it was given.

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "rescuemap/server/http_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto t = rescuemap::server::parse_target(text);
  if (!t) return 0;
  if (t->path.empty() || t->path.front() != '/') __builtin_trap();
  if (rescuemap::server::is_safe_path(t->path)) {
    const std::string_view p = t->path;
    if (p == "/.." || p.find("/../") != std::string_view::npos ||
        (p.size() >= 3 && p.substr(p.size() - 3) == "/.."))
      __builtin_trap();
  }
  for (const auto& [k, v] : t->query) (void)t->get(k);
  return 0;
}
