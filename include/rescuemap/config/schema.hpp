#pragma once
// rescuemap::config: one reflected schema per parameter struct. A Schema<T>
// lists T's settable fields once (dotted key, member, unit, allowed range, help,
// file-to-struct scale); everything that spells a parameter is derived from it:
// reading a profile (config/yaml.hpp), writing one (`--print-config`, dumps),
// range checks, command-line flags (apps) and the docs table (docs/config.md).
// A new parameter is one line in its struct's schema.
//
// The schema is type-erased per field (accessors on a void* to the root
// object), so one non-template reader, writer and checker serve every struct.
// Header-only and free of yaml-cpp: it depends on core only.

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "rescuemap/core/error.hpp"

namespace rescuemap::config {

enum class Type { kDouble, kInt, kBool, kString, kEnum };

// "1e4", "0.25", "1e-6": a bound as a person writes it (the range texts in
// messages, comments and docs). Exact round trip is not needed here.
inline std::string short_number(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (v != 0.0) {
    const double e = std::floor(std::log10(std::fabs(v)));
    const double m = v / std::pow(10.0, e);
    if ((std::fabs(v) >= 1e4 || std::fabs(v) < 1e-3) && std::fabs(m - std::round(m)) < 1e-9) {
      char buf[48];
      std::snprintf(buf, sizeof buf, "%de%d", static_cast<int>(std::round(m)), static_cast<int>(e));
      return buf;
    }
  }
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.12g", v);
  return buf;
}

// A double as a YAML float that reads back bit-identically: the shortest
// round-trip digits (%.17g is exact; shorter is tried first), and always a '.'
// so YAML 1.1 readers see a float too ("1.0", "1.0e-06").
// With a scale (a struct value in radians, the file in degrees): the shortest
// file value x with x · scale == stored, so the struct value reads back exactly
// and 90° prints as 90.0, not as 90.00000000000001.
inline std::string exact_number(double stored, double scale = 1.0) {
  const double v = stored / scale;
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  char buf[64];
  for (int prec = 1; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, v);
    if (std::strtod(buf, nullptr) * scale == stored) {
      // %g writes 90 at one digit as 9e+01: the same digits in fixed notation read better.
      const int e10 = v == 0.0 ? 0 : static_cast<int>(std::floor(std::log10(std::fabs(v))));
      if (std::strchr(buf, 'e') != nullptr && e10 >= 0 && e10 < 16)
        std::snprintf(buf, sizeof buf, "%.*f", std::max(0, prec - 1 - e10), v);
      break;
    }
  }
  std::string s = buf;
  const auto e = s.find_first_of("eE");
  const std::string mant = s.substr(0, e);
  if (mant.find('.') == std::string::npos) s.insert(e == std::string::npos ? s.size() : e, ".0");
  return s;
}

// Allowed values of a number: an interval (each end open or closed) plus
// special values outside it with a meaning ("0 = off").
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;
  std::vector<std::pair<double, std::string>> special;  // value, meaning

  static Range closed(double lo, double hi) { return {lo, hi, false, false, {}}; }
  static Range open_closed(double lo, double hi) { return {lo, hi, true, false, {}}; }
  static Range at_least(double lo) { return {lo, std::numeric_limits<double>::infinity(), false, true, {}}; }
  Range& or_special(double value, std::string meaning) {
    special.emplace_back(value, std::move(meaning));
    return *this;
  }

  bool contains(double v) const {
    for (const auto& s : special)
      if (v == s.first) return true;
    if (std::isnan(v)) return false;
    if (lo_open ? !(v > lo) : !(v >= lo)) return false;
    if (hi_open ? !(v < hi) : !(v <= hi)) return false;
    return true;
  }
  // "[0, 1e4]", "(0, 1]", "[1e-9, 1e6] or 0 = estimated"
  std::string text() const {
    std::string t = std::string(lo_open ? "(" : "[") + short_number(lo) + ", " + short_number(hi) + (hi_open ? ")" : "]");
    for (const auto& s : special) t += " or " + short_number(s.first) + " = " + s.second;
    return t;
  }
};

// One settable parameter. Accessors take the root object of the schema the
// field belongs to (nesting composes them), values travel as text: the YAML
// scalar or the command-line argument, in file units (before `scale`).
struct Field {
  std::string key;   // dotted, from the root: "icp.max_dist"
  Type type = Type::kDouble;
  std::string unit;  // "m", "deg", "m^2", "s", "" (unit-free)
  std::string help;  // what it does and why, one line
  std::optional<Range> range;       // in file units; checked by check() (kDouble, kInt)
  double scale = 1.0;               // struct value = file value × scale (deg in the file, rad in the struct)
  std::vector<std::string> choices; // kEnum (and kBool: true, false)

  std::function<std::string(const void*)> get;            // value as a YAML scalar
  // Parses and assigns; a bad value throws InvalidArgument saying what is wanted
  // ("needs a number, not 'far'"), which value_error() prefixes with the key.
  std::function<void(void*, const std::string&)> set;
  std::function<double(const void*)> number;              // kDouble / kInt: value in file units

  // "m, (0, 1e6]" etc.: unit and range, the part of the comment that the schema knows.
  std::string range_text() const { return range ? range->text() : std::string(); }
  std::string type_name() const {
    switch (type) {
      case Type::kDouble: return "number";
      case Type::kInt: return "integer";
      case Type::kBool: return "bool";
      case Type::kString: return "text";
      case Type::kEnum: return "name";
    }
    return "?";
  }
};

// A section (a YAML mapping) with its comment: "icp", "loop".
struct Section {
  std::string key;
  std::string help;
};

namespace detail {

inline bool parse_double_text(const std::string& s, double& v) {
  if (s.empty()) return false;
  if (s == ".inf" || s == ".Inf" || s == ".INF" || s == "+.inf") {
    v = std::numeric_limits<double>::infinity();
    return true;
  }
  if (s == "-.inf" || s == "-.Inf" || s == "-.INF") {
    v = -std::numeric_limits<double>::infinity();
    return true;
  }
  if (s == ".nan" || s == ".NaN" || s == ".NAN") {
    v = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  // strtod alone would take "nan", "inf", hex floats and leading blanks.
  for (char c : s)
    if (!((c >= '0' && c <= '9') || c == '.' || c == 'e' || c == 'E' || c == '+' || c == '-')) return false;
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

inline bool parse_int_text(const std::string& s, long long& v) {
  if (s.empty()) return false;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (!((s[i] >= '0' && s[i] <= '9') || (i == 0 && (s[i] == '-' || s[i] == '+')))) return false;
  errno = 0;
  char* end = nullptr;
  v = std::strtoll(s.c_str(), &end, 10);
  return errno == 0 && end == s.c_str() + s.size();
}

// YAML 1.1 booleans as yaml-cpp reads them.
inline bool parse_bool_text(const std::string& s, bool& v) {
  for (const char* t : {"true", "True", "TRUE", "yes", "Yes", "YES", "on", "On", "ON", "y", "Y"})
    if (s == t) return v = true, true;
  for (const char* f : {"false", "False", "FALSE", "no", "No", "NO", "off", "Off", "OFF", "n", "N"})
    if (s == f) return v = false, true;
  return false;
}

}  // namespace detail

// The fields of T. Built once per struct by its *_schema() function; nest()
// embeds a member struct's schema under a key prefix ("icp." makes a section,
// "scan_context_" flattens into the current one).
template <class T>
class Schema {
 public:
  // A double member; `scale` turns file units into struct units.
  Schema& num(std::string key, double T::*m, std::string unit, std::optional<Range> range, std::string help,
              double scale = 1.0) {
    Field f = base(std::move(key), Type::kDouble, std::move(unit), std::move(help));
    f.range = std::move(range);
    f.scale = scale;
    f.get = [m, scale](const void* p) { return exact_number(static_cast<const T*>(p)->*m, scale); };
    f.number = [m, scale](const void* p) { return static_cast<const T*>(p)->*m / scale; };
    f.set = [m, scale](void* p, const std::string& s) {
      double v = 0.0;
      if (!detail::parse_double_text(s, v)) throw InvalidArgument("needs a number, not '" + s + "'");
      static_cast<T*>(p)->*m = v * scale;
    };
    return push(std::move(f));
  }
  Schema& integer(std::string key, int T::*m, std::string unit, std::optional<Range> range, std::string help) {
    Field f = base(std::move(key), Type::kInt, std::move(unit), std::move(help));
    f.range = std::move(range);
    f.get = [m](const void* p) { return std::to_string(static_cast<const T*>(p)->*m); };
    f.number = [m](const void* p) { return static_cast<double>(static_cast<const T*>(p)->*m); };
    f.set = [m](void* p, const std::string& s) {
      long long v = 0;
      if (!detail::parse_int_text(s, v) || v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
        throw InvalidArgument("needs an integer, not '" + s + "'");
      static_cast<T*>(p)->*m = static_cast<int>(v);
    };
    return push(std::move(f));
  }
  // An unsigned count (std::size_t, std::uint64_t: seeds, scan limits); type kInt.
  template <class U>
    requires std::is_unsigned_v<U>
  Schema& count(std::string key, U T::*m, std::string unit, std::optional<Range> range, std::string help) {
    Field f = base(std::move(key), Type::kInt, std::move(unit), std::move(help));
    f.range = std::move(range);
    f.get = [m](const void* p) { return std::to_string(static_cast<const T*>(p)->*m); };
    f.number = [m](const void* p) { return static_cast<double>(static_cast<const T*>(p)->*m); };
    f.set = [m](void* p, const std::string& s) {
      bool digits = !s.empty();
      for (char c : s) digits = digits && c >= '0' && c <= '9';
      errno = 0;
      const unsigned long long v = digits ? std::strtoull(s.c_str(), nullptr, 10) : 0;
      if (!digits || errno != 0 || v > std::numeric_limits<U>::max())
        throw InvalidArgument("needs a whole number >= 0, not '" + s + "'");
      static_cast<T*>(p)->*m = static_cast<U>(v);
    };
    return push(std::move(f));
  }
  Schema& boolean(std::string key, bool T::*m, std::string help) {
    Field f = base(std::move(key), Type::kBool, "", std::move(help));
    f.choices = {"true", "false"};
    f.get = [m](const void* p) { return std::string(static_cast<const T*>(p)->*m ? "true" : "false"); };
    f.set = [m](void* p, const std::string& s) {
      bool v = false;
      if (!detail::parse_bool_text(s, v)) throw InvalidArgument("needs true or false, not '" + s + "'");
      static_cast<T*>(p)->*m = v;
    };
    return push(std::move(f));
  }
  // `check` (optional) refuses a malformed text with InvalidArgument("needs ..."), as
  // a number field refuses a word: a pace "real | max | N" is text with a rule.
  Schema& text(std::string key, std::string T::*m, std::string help,
               std::function<void(const std::string&)> check = {}) {
    Field f = base(std::move(key), Type::kString, "", std::move(help));
    f.get = [m](const void* p) { return static_cast<const T*>(p)->*m; };
    f.set = [m, check](void* p, const std::string& s) {
      if (check) check(s);
      static_cast<T*>(p)->*m = s;
    };
    return push(std::move(f));
  }
  // An enum spelled by name; from_name throws InvalidArgument listing the names.
  template <class E>
  Schema& enumeration(std::string key, E T::*m, std::vector<E> values, std::string (*to_name)(E),
                      E (*from_name)(const std::string&), std::string help) {
    Field f = base(std::move(key), Type::kEnum, "", std::move(help));
    for (E e : values) f.choices.push_back(to_name(e));
    f.get = [m, to_name](const void* p) { return to_name(static_cast<const T*>(p)->*m); };
    f.set = [m, from_name](void* p, const std::string& s) { static_cast<T*>(p)->*m = from_name(s); };
    return push(std::move(f));
  }
  // Same, for enums whose name functions return const char* or take a const ref.
  template <class E, class ToName, class FromName>
  Schema& enumeration_fn(std::string key, E T::*m, std::vector<E> values, ToName to_name, FromName from_name,
                         std::string help) {
    Field f = base(std::move(key), Type::kEnum, "", std::move(help));
    for (E e : values) f.choices.push_back(std::string(to_name(e)));
    f.get = [m, to_name](const void* p) { return std::string(to_name(static_cast<const T*>(p)->*m)); };
    f.set = [m, from_name](void* p, const std::string& s) { static_cast<T*>(p)->*m = from_name(s); };
    return push(std::move(f));
  }

  // Embeds `sub` (the schema of member `m`) with every key prefixed. A prefix
  // ending in '.' opens a section with comment `help`.
  template <class S>
  Schema& nest(const std::string& prefix, S T::*m, const Schema<S>& sub, std::string help = "") {
    if (!prefix.empty() && prefix.back() == '.') sections_.push_back({prefix.substr(0, prefix.size() - 1), std::move(help)});
    for (const Section& s : sub.sections()) sections_.push_back({prefix + s.key, s.help});
    for (const Field& inner : sub.fields()) {
      Field f = inner;
      f.key = prefix + inner.key;
      auto g = inner.get;
      auto st = inner.set;
      f.get = [m, g](const void* p) { return g(&(static_cast<const T*>(p)->*m)); };
      f.set = [m, st](void* p, const std::string& s) { st(&(static_cast<T*>(p)->*m), s); };
      if (inner.number) {
        auto n = inner.number;
        f.number = [m, n](const void* p) { return n(&(static_cast<const T*>(p)->*m)); };
      }
      push(std::move(f));
    }
    return *this;
  }
  // A section of this struct's own fields (the fields added next carry the prefix in their key).
  Schema& section(std::string key, std::string help) {
    sections_.push_back({std::move(key), std::move(help)});
    return *this;
  }

  const std::vector<Field>& fields() const { return fields_; }
  const std::vector<Section>& sections() const { return sections_; }
  const Field* find(const std::string& key) const {
    for (const Field& f : fields_)
      if (f.key == key) return &f;
    return nullptr;
  }
  const Field& at(const std::string& key) const {
    if (const Field* f = find(key)) return *f;
    throw std::logic_error("schema has no key '" + key + "'");
  }
  const Section* find_section(const std::string& key) const {
    for (const Section& s : sections_)
      if (s.key == key) return &s;
    return nullptr;
  }

 private:
  static Field base(std::string key, Type type, std::string unit, std::string help) {
    Field f;
    f.key = std::move(key);
    f.type = type;
    f.unit = std::move(unit);
    f.help = std::move(help);
    return f;
  }
  Schema& push(Field f) {
    fields_.push_back(std::move(f));
    return *this;
  }
  std::vector<Field> fields_;
  std::vector<Section> sections_;
};

// Range checks of every field: InvalidArgument "<prefix><key> = <value> is out
// of range <range>" (the format of require_in_range, core/error.hpp); `prefix`
// names where the struct sits in a profile ("rejection."). Cross-field rules
// stay in the structs' validate().
template <class T>
void check(const Schema<T>& schema, const T& obj, const std::string& prefix = "") {
  for (const Field& f : schema.fields()) {
    if (!f.range || !f.number) continue;
    const double v = f.number(&obj);
    if (!f.range->contains(v))
      throw InvalidArgument(prefix + f.key + " = " + short_number(v) + " is out of range " + f.range->text() +
                            (f.unit.empty() ? "" : " (" + f.unit + ")"));
  }
}

// "'icp.max_dist' needs a number, not 'far'": a field's refusal with its key.
inline std::string value_error(const std::string& key, const std::exception& e) {
  const std::string what = e.what();
  return "'" + key + "'" + (what.rfind("needs ", 0) == 0 ? " " : ": ") + what;
}

// Sets one field from text (a flag's argument, `--set key=value`); the
// InvalidArgument names the key. Unknown keys are refused listing the nearest.
template <class T>
void set_value(const Schema<T>& schema, T& obj, const std::string& key, const std::string& value) {
  const Field* f = schema.find(key);
  if (f == nullptr) throw InvalidArgument("unknown key '" + key + "'");
  try {
    f->set(&obj, value);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(value_error(key, e));
  }
}

// Comment text of a field: "m, help [range]" (choices for enums).
inline std::string comment_of(const Field& f) {
  std::string c = f.unit.empty() ? f.help : f.unit + ", " + f.help;
  if (f.type == Type::kEnum) {
    std::string names;
    for (const std::string& n : f.choices) names += (names.empty() ? "" : " | ") + n;
    c = names + (c.empty() ? "" : ": " + c);
  }
  if (f.range) c += (c.empty() ? "" : " ") + f.range->text();
  return c;
}

namespace detail {

inline std::string yaml_scalar(const Field& f, const std::string& v) {
  if (f.type != Type::kString) return v;
  bool plain = !v.empty();
  for (char c : v)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' || c == '/')) plain = false;
  bool dummy_b = false;
  double dummy_d = 0.0;
  if (plain && (parse_bool_text(v, dummy_b) || parse_double_text(v, dummy_d) || v == "null" || v == "~")) plain = false;
  if (plain) return v;
  std::string q = "\"";
  for (char c : v) {
    if (c == '"' || c == '\\') q += '\\';
    q += c;
  }
  return q + "\"";
}

inline std::string pad_comment(std::string line, const std::string& comment, std::size_t column) {
  if (comment.empty()) return line + "\n";
  if (line.size() + 1 < column) line.resize(column - 1, ' ');
  else line += ' ';
  return line + "# " + comment + "\n";
}

}  // namespace detail

// T as YAML, every key with its comment (unit, help, range), sections in
// schema order and a blank line before each top-level section. `header` lines
// come first as they are. Reads back with config::read_yaml to an equal T.
template <class T>
std::string to_yaml(const Schema<T>& schema, const T& obj, const std::string& header = "",
                    std::size_t column = 32) {
  std::string out = header;
  std::vector<std::string> open;  // the section path of the previous field
  for (const Field& f : schema.fields()) {
    std::vector<std::string> parts;
    for (std::size_t a = 0, b; a <= f.key.size(); a = b + 1) {
      b = f.key.find('.', a);
      if (b == std::string::npos) b = f.key.size();
      parts.push_back(f.key.substr(a, b - a));
    }
    const std::string leaf = parts.back();
    parts.pop_back();
    std::size_t common = 0;
    while (common < open.size() && common < parts.size() && open[common] == parts[common]) ++common;
    open.resize(common);
    for (std::size_t i = common; i < parts.size(); ++i) {
      std::string path;
      for (std::size_t k = 0; k <= i; ++k) path += (k ? "." : "") + parts[k];
      const Section* s = schema.find_section(path);
      if (i == 0 && !out.empty() && out.compare(out.size() - std::min<std::size_t>(out.size(), 2), 2, "\n\n") != 0)
        out += "\n";
      out += detail::pad_comment(std::string(2 * i, ' ') + parts[i] + ":", s ? s->help : "", column);
      open.push_back(parts[i]);
    }
    out += detail::pad_comment(std::string(2 * parts.size(), ' ') + leaf + ": " + detail::yaml_scalar(f, f.get(&obj)),
                               comment_of(f), column);
  }
  return out;
}

inline std::string markdown_escape(std::string s) {
  std::string o;
  for (char c : s) {
    if (c == '|') o += "\\|";
    else o += c;
  }
  return o;
}

// The reference table of docs/config.md: key, default, unit, range, meaning.
template <class T>
std::string markdown_table(const Schema<T>& schema, const T& defaults) {
  std::string out = "| key | default | unit | allowed | meaning |\n|---|---|---|---|---|\n";
  for (const Field& f : schema.fields()) {
    std::string allowed = f.range_text();
    if (f.type == Type::kEnum || f.type == Type::kBool) {
      allowed.clear();
      for (const std::string& n : f.choices) allowed += (allowed.empty() ? "" : ", ") + n;
    }
    const std::string& help = f.help;
    const std::string v = f.get(&defaults);
    out += "| `" + f.key + "` | `" + (v.empty() ? "\"\"" : v) + "` | " + f.unit + " | " + markdown_escape(allowed) +
           " | " + markdown_escape(help) + " |\n";
  }
  return out;
}

}  // namespace rescuemap::config
