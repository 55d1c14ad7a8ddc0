#pragma once
// The schema of SearchParams (rescuemap/config/schema.hpp): the keys of a map
// profile's search: section (MapperParams::search), with unit, range and help.
// SearchParams::validate() checks these ranges through it, so a range is
// spelled once for profiles, flags, docs and the factory.

#include "rescuemap/config/schema.hpp"
#include "rescuemap/search/factory.hpp"

namespace rescuemap {

inline const config::Schema<SearchParams>& search_schema() {
  using config::Range;
  using P = SearchParams;
  static const config::Schema<SearchParams> s = [] {
    config::Schema<SearchParams> x;
    x.integer("leaf_size", &P::leaf_size, "", Range::closed(0, 256),
              "bucket size of the tree backends (kdtree, nanoflann, ann, flann, incremental); 0 = each backend's "
              "tuned default")
        .integer("trees", &P::trees, "", Range::closed(1, 64), "flann-rand: randomised trees (Muja & Lowe 2009)")
        .integer("checks", &P::checks, "", Range::closed(1, 1e6), "flann-rand: leaves checked per query");
    return x;
  }();
  return s;
}

}  // namespace rescuemap
