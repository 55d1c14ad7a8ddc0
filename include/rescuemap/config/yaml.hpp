#pragma once
// Reading a profile into a struct through its schema (config/schema.hpp).
// Header-only, the one part of rescuemap::config that needs yaml-cpp: whoever
// includes it links yaml-cpp. Every refusal is a ParseError naming the file
// and line: unknown keys (with the keys known there), a mapping where a value
// belongs or the reverse, a value of the wrong type, a value out of its range
// (with the range). Writing is config::to_yaml (no yaml-cpp needed).

#include <filesystem>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "rescuemap/config/schema.hpp"
#include "rescuemap/core/error.hpp"

namespace rescuemap::config {

struct ReadOptions {
  // Old spellings still read: {old dotted key, current key}; each use adds a
  // deprecation warning to ReadResult (the front end prints it).
  std::vector<std::pair<std::string, std::string>> aliases;
  // Top-level keys that belong to someone else (skipped, not refused).
  std::set<std::string> ignore;
  // Where the schema's root sits in the file, for messages: "mapper." in a serve profile.
  std::string display_prefix;
};

struct ReadResult {
  std::vector<std::string> keys_set;   // dotted keys the profile set, in file order
  std::vector<std::string> warnings;   // "file:line: 'voxel' is deprecated, write 'voxel.size'"
};

namespace detail {

[[noreturn]] inline void fail_yaml(const std::string& source, const YAML::Mark& mark, const std::string& what) {
  if (mark.line >= 0) throw ParseError(source, ParseError::Where::kLine, static_cast<std::size_t>(mark.line) + 1, what);
  throw ParseError(source, ParseError::Where::kNone, 0, what);
}

// The keys the schema knows directly below `prefix` ("" = the root).
inline std::string known_below(const std::vector<Field>& fields, const std::string& prefix) {
  std::vector<std::string> names;
  for (const Field& f : fields) {
    if (f.key.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string rest = f.key.substr(prefix.size());
    const std::string head = rest.substr(0, rest.find('.'));
    bool seen = false;
    for (const std::string& n : names) seen = seen || n == head;
    if (!seen) names.push_back(head);
  }
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
  return list;
}

inline bool is_section(const std::vector<Field>& fields, const std::string& path) {
  for (const Field& f : fields)
    if (f.key.size() > path.size() && f.key.compare(0, path.size(), path) == 0 && f.key[path.size()] == '.') return true;
  return false;
}

inline void read_node(const std::vector<Field>& fields, void* obj, const YAML::Node& node, const std::string& prefix,
                      const std::string& source, const ReadOptions& opt, ReadResult& result) {
  const std::string& dp = opt.display_prefix;
  const std::string where = prefix.empty() ? (dp.empty() ? std::string("the profile") : "'" + dp.substr(0, dp.size() - 1) + "'")
                                           : "'" + dp + prefix.substr(0, prefix.size() - 1) + "'";
  if (!node.IsMap()) fail_yaml(source, node.Mark(), where + " must be a mapping of keys to values");
  for (const auto& kv : node) {
    std::string key;
    try {
      key = kv.first.as<std::string>();
    } catch (const YAML::Exception&) {
      fail_yaml(source, kv.first.Mark(), "a key of " + where + " is not a name");
    }
    if (prefix.empty() && opt.ignore.count(key)) continue;
    std::string path = prefix + key;
    const YAML::Node& value = kv.second;
    const bool section = is_section(fields, path);
    const Field* field = nullptr;
    for (const Field& f : fields)
      if (f.key == path) field = &f;
    if (field == nullptr && !(section && (value.IsMap() || value.IsNull()))) {
      for (const auto& [old_key, new_key] : opt.aliases) {
        if (old_key != path) continue;
        for (const Field& f : fields)
          if (f.key == new_key) field = &f;
        if (field != nullptr) {
          result.warnings.push_back(source + ":" + std::to_string(kv.first.Mark().line + 1) + ": '" + dp + old_key +
                                    "' is deprecated, write '" + dp + new_key + "'");
          path = new_key;
        }
      }
    }
    if (field == nullptr && section) {
      if (value.IsNull()) continue;  // "icp:" with nothing below: all defaults
      read_node(fields, obj, value, path + ".", source, opt, result);
      continue;
    }
    if (field == nullptr)
      fail_yaml(source, kv.first.Mark(),
                "unknown key '" + dp + path + "' (known here: " + known_below(fields, prefix) + ")");
    // "dump:" or "dump: ~" with nothing: an empty text (a path that is off).
    const bool empty_text = value.IsNull() && field->type == Type::kString;
    if (!value.IsScalar() && !empty_text) fail_yaml(source, value.Mark(), "'" + dp + path + "' needs a single value");
    try {
      field->set(obj, empty_text ? std::string() : value.Scalar());
    } catch (const InvalidArgument& e) {
      fail_yaml(source, value.Mark(), value_error(dp + path, e));
    }
    if (field->range && field->number) {
      const double v = field->number(obj);
      if (!field->range->contains(v))
        fail_yaml(source, value.Mark(),
                  dp + path + " = " + value.Scalar() + " is out of range " + field->range->text() +
                      (field->unit.empty() ? "" : " (" + field->unit + ")"));
    }
    result.keys_set.push_back(path);
  }
}

}  // namespace detail

// Applies every key of `node` to `obj` (keys not present keep their value).
template <class T>
ReadResult read_yaml(const Schema<T>& schema, const YAML::Node& node, T& obj, const std::string& source,
                     const ReadOptions& opt = {}) {
  ReadResult result;
  if (!node || node.IsNull()) return result;  // an empty profile: nothing changes
  detail::read_node(schema.fields(), &obj, node, "", source, opt, result);
  return result;
}

// The same from text; YAML syntax errors name the line too.
inline YAML::Node parse_yaml_text(const std::string& text, const std::string& source) {
  try {
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    detail::fail_yaml(source, e.mark, e.msg);
  }
}

template <class T>
ReadResult read_yaml_text(const Schema<T>& schema, const std::string& text, T& obj, const std::string& source,
                          const ReadOptions& opt = {}) {
  return read_yaml(schema, parse_yaml_text(text, source), obj, source, opt);
}

}  // namespace rescuemap::config
