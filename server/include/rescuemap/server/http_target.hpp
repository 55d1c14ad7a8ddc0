#pragma once
// The request target of an HTTP request, decoded: the path (percent-decoded)
// and the query parameters (percent- and '+'-decoded), per RFC 3986 section 2.1
// and the application/x-www-form-urlencoded rules browsers use for queries.

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace rescuemap::server {

struct HttpTarget {
  std::string path;  // decoded, starts with '/'
  std::vector<std::pair<std::string, std::string>> query;  // decoded, in order

  bool has(std::string_view key) const;
  // The first value of `key`, or nullopt.
  std::optional<std::string> get(std::string_view key) const;
};

// nullopt for a target that is not origin-form ("/..."), or a malformed
// percent escape ("%zz", a truncated "%4").
std::optional<HttpTarget> parse_target(std::string_view target);

// Percent-decodes `s` ('+' becomes a space when plus_is_space); nullopt on a malformed escape.
std::optional<std::string> percent_decode(std::string_view s, bool plus_is_space);

// False for a decoded path the static file handler must not follow: not
// starting with '/', containing NUL or a backslash, or a ".." segment.
bool is_safe_path(std::string_view path);

}  // namespace rescuemap::server
