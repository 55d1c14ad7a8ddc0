#pragma once
// Command-line flags bound to schema keys (rescuemap/config/schema.hpp): the
// help of each flag shows the key, unit, range and the default taken from the
// struct, and a given flag's value is set through the schema (parsed and
// range-checked there, refused with the key and range: exit 2). `--set
// KEY=VALUE` reaches every key of the schema. Front ends (map, demo, serve, simulate) keep their
// flag names; only the spelling of what a flag means lives in the schema.

#include <deque>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "rescuemap/config/schema.hpp"
#include "rescuemap/core/error.hpp"

namespace rescuemap::app {

template <class T>
class ConfigFlags {
 public:
  ConfigFlags(const config::Schema<T>& schema, T defaults) : schema_(schema), defaults_(std::move(defaults)) {}
  ConfigFlags(const ConfigFlags&) = delete;  // CLI11 keeps pointers into bindings_
  ConfigFlags& operator=(const ConfigFlags&) = delete;

  // "key: help; unit, range, default X" for the help of a flag (or a hand-written one).
  std::string describe(const std::string& key) const {
    const config::Field& f = schema_.at(key);
    std::string d = key + ": " + f.help;
    std::string tail = f.unit;
    if (f.type == config::Type::kEnum) {
      std::string names;
      for (const std::string& n : f.choices) names += (names.empty() ? "" : " | ") + n;
      tail += (tail.empty() ? "" : ", ") + names;
    }
    if (f.range) tail += (tail.empty() ? "" : ", ") + f.range->text();
    const std::string v = f.get(&defaults_);
    tail += (tail.empty() ? "" : ", ") + std::string("default ") + (v.empty() ? "\"\"" : v);
    return d + " (" + tail + ")";
  }

  // A flag taking one value per key: "--max-dist" -> {"icp.max_dist"}; "--max-jump" -> two keys.
  CLI::Option* option(CLI::App& app, const std::string& flag, std::vector<std::string> keys, std::string help = "") {
    Binding& b = bindings_.emplace_back();
    b.keys = std::move(keys);
    if (help.empty()) {
      for (const std::string& k : b.keys) help += (help.empty() ? "" : "; ") + describe(k);
    }
    b.option = app.add_option(flag, b.values, help);
    b.option->expected(static_cast<int>(b.keys.size()));
    if (b.keys.size() == 1) b.option->type_name(type_name(schema_.at(b.keys[0])));
    return b.option;
  }
  // An on/off flag of a bool key: "--relax,!--no-relax".
  CLI::Option* flag(CLI::App& app, const std::string& flags, const std::string& key, std::string help = "") {
    Binding& b = bindings_.emplace_back();
    b.keys = {key};
    b.is_flag = true;
    b.option = app.add_flag(flags, b.on, help.empty() ? describe(key) : help);
    return b.option;
  }
  // --set KEY=VALUE, repeatable: any key of the schema.
  CLI::Option* set_option(CLI::App& app) {
    return app.add_option("--set", set_, "KEY=VALUE: set any profile key (docs/config.md lists them), "
                                         "e.g. --set icp.kernel=huber; after the other flags")
        ->type_name("KEY=VALUE")
        ->allow_extra_args(false);
  }

  // Applies the given flags (in the order they were defined), then every --set.
  void apply(T& obj) const {
    for (const Binding& b : bindings_) {
      if (b.option->count() == 0) continue;
      if (b.is_flag) {
        set_checked(obj, b.keys[0], b.on ? "true" : "false", b.option->get_name());
        continue;
      }
      for (std::size_t i = 0; i < b.keys.size() && i < b.values.size(); ++i)
        set_checked(obj, b.keys[i], b.values[i], b.option->get_name());
    }
    for (const std::string& kv : set_) {
      const auto eq = kv.find('=');
      if (eq == std::string::npos || eq == 0) throw InvalidArgument("--set '" + kv + "': write KEY=VALUE");
      const std::string key = kv.substr(0, eq);
      if (schema_.find(key) == nullptr) throw InvalidArgument("--set: unknown key '" + key + "' (docs/config.md)");
      set_checked(obj, key, kv.substr(eq + 1), "--set");
    }
  }
  const config::Schema<T>& schema() const { return schema_; }
  const T& defaults() const { return defaults_; }

 private:
  struct Binding {
    std::vector<std::string> keys;
    std::vector<std::string> values;
    bool on = false;
    bool is_flag = false;
    CLI::Option* option = nullptr;
  };
  static std::string type_name(const config::Field& f) {
    switch (f.type) {
      case config::Type::kDouble: return f.unit.empty() ? "X" : f.unit == "deg" ? "DEG" : "M";
      case config::Type::kInt: return "N";
      case config::Type::kBool: return "BOOL";
      case config::Type::kString:
      case config::Type::kEnum: return "NAME";
    }
    return "VALUE";
  }
  void set_checked(T& obj, const std::string& key, const std::string& value, const std::string& flag) const {
    const config::Field& f = schema_.at(key);
    try {
      f.set(&obj, value);
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(flag + ": " + config::value_error(key, e));
    }
    if (f.range && f.number && !f.range->contains(f.number(&obj)))
      throw InvalidArgument(flag + ": " + key + " = " + value + " is out of range " + f.range->text() +
                            (f.unit.empty() ? "" : " (" + f.unit + ")"));
  }

  const config::Schema<T>& schema_;
  T defaults_;
  std::deque<Binding> bindings_;  // stable addresses: CLI11 writes into them
  std::vector<std::string> set_;
};

}  // namespace rescuemap::app
