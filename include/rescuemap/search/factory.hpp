#pragma once
// Backends by name, at the edge (CLI, config). Names: brute, kdtree, nanoflann,
// ann, ann-bd, flann, flann-rand, incremental. The ANN and FLANN peers are
// optional at build time (RESCUEMAP_WITH_ANN / RESCUEMAP_WITH_FLANN, and only
// where the libraries are installed); the others are always there.

#include <memory>
#include <string>
#include <vector>

#include "rescuemap/search/incremental_index.hpp"
#include "rescuemap/search/nn_index.hpp"

namespace rescuemap {

// Ranges and help: search_schema.hpp (validate() checks through it).
struct SearchParams {
  int leaf_size = 0;            // bucket size for the tree backends; 0 = each backend's tuned default
  int trees = 4;                // flann-rand: randomised trees
  int checks = 64;              // flann-rand: leaves checked per query
  void validate() const;        // InvalidArgument "search.<key> = v is out of range [..]"
  bool operator==(const SearchParams&) const = default;
};

// Throws InvalidArgument listing the valid names for an unknown name, and
// Unavailable naming the missing library for a peer backend this build lacks.
std::unique_ptr<NearestNeighborIndex> make_nn_index(const std::string& name, const SearchParams& params = {});
std::vector<std::string> nn_backend_names();        // the backends built into this library
std::vector<std::string> nn_backend_known_names();  // every name, built or not
bool nn_backend_available(const std::string& name); // built into this library (false for unknown names)
// The refusals of make_nn_index for a name, without building anything: InvalidArgument
// listing the valid names for an unknown one, Unavailable naming the missing library.
void require_nn_backend(const std::string& name);
// The IncrementalIndex settings `params` stand for (leaf_size; its own cell size).
IncrementalIndexParams incremental_index_params(const SearchParams& params);

}  // namespace rescuemap
