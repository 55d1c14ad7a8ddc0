#pragma once
// Backends by name, at the edge (CLI, config). Names: brute, kdtree, nanoflann,
// ann, ann-bd, flann, flann-rand, incremental.

#include <memory>
#include <string>
#include <vector>

#include "rescuemap/search/nn_index.hpp"

namespace rescuemap {

struct SearchParams {
  int leaf_size = 0;            // bucket size for the tree backends; 0 = each backend's tuned default; [0, 256]
  int trees = 4;                // flann-rand: randomised trees, [1, 64]
  int checks = 64;              // flann-rand: leaves checked per query, [1, 1e6]
  void validate() const;
};

// Throws InvalidArgument listing the valid names for an unknown name.
std::unique_ptr<NearestNeighborIndex> make_nn_index(const std::string& name, const SearchParams& params = {});
std::vector<std::string> nn_backend_names();

}  // namespace rescuemap
