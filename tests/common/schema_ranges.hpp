#pragma once
// For the tests of validate() through a schema: for every ranged field of a
// schema, a value just beyond each end (in file units, as text a profile would
// hold), with the struct it was set on, so a test can check the refusal names
// the field. Unbounded ends are skipped.

#include <cmath>
#include <string>

#include "rescuemap/config/schema.hpp"

namespace rescuemap::testing {

template <class T, class Fn>
void for_each_value_beyond_range(const config::Schema<T>& schema, const T& base, Fn&& fn) {
  for (const config::Field& f : schema.fields()) {
    if (!f.range || !f.number) continue;
    for (const double v : {f.range->lo - 1.0, f.range->hi * 2.0 + 1.0}) {
      if (!std::isfinite(v) || f.range->contains(v)) continue;
      T obj = base;
      f.set(&obj, f.type == config::Type::kInt ? std::to_string(static_cast<long long>(v)) : config::exact_number(v));
      fn(f, obj);
    }
  }
}

}  // namespace rescuemap::testing
