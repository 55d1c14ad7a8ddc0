#include "rescuemap/search/factory.hpp"

#include "rescuemap/core/error.hpp"
#include "rescuemap/search/backends/ann_index.hpp"
#include "rescuemap/search/backends/brute_force.hpp"
#include "rescuemap/search/backends/flann_index.hpp"
#include "rescuemap/search/backends/nanoflann_index.hpp"
#include "rescuemap/search/incremental_index.hpp"
#include "rescuemap/search/kdtree.hpp"

namespace rescuemap {

void SearchParams::validate() const {
  require_in_range("search.leaf_size", leaf_size, 0, 256);
  require_in_range("search.trees", trees, 1, 64);
  require_in_range("search.checks", checks, 1, 1e6);
}

std::vector<std::string> nn_backend_names() {
  return {"brute", "kdtree", "nanoflann", "ann", "ann-bd", "flann", "flann-rand", "incremental"};
}

std::unique_ptr<NearestNeighborIndex> make_nn_index(const std::string& name, const SearchParams& p) {
  p.validate();
  auto leaf = [&](int fallback) { return p.leaf_size > 0 ? p.leaf_size : fallback; };
  if (name == "brute") return std::make_unique<BruteForceIndex>();
  if (name == "kdtree") {
    KdTreeParams kp;
    kp.leaf_size = leaf(kp.leaf_size);
    return std::make_unique<KdTree>(kp);
  }
  if (name == "nanoflann") {
    NanoflannParams np;
    np.leaf_size = leaf(np.leaf_size);
    return std::make_unique<NanoflannIndex>(np);
  }
  if (name == "ann" || name == "ann-bd") {
    AnnParams ap;
    ap.bucket_size = leaf(ap.bucket_size);
    return std::make_unique<AnnIndex>(name == "ann" ? AnnIndex::Kind::kKdTree : AnnIndex::Kind::kBdTree, ap);
  }
  if (name == "flann" || name == "flann-rand") {
    FlannParams fp;
    fp.leaf_size = leaf(fp.leaf_size);
    fp.trees = p.trees;
    fp.checks = p.checks;
    return std::make_unique<FlannIndex>(name == "flann" ? FlannIndex::Kind::kSingle : FlannIndex::Kind::kRandomized,
                                        fp);
  }
  if (name == "incremental") {
    IncrementalIndexParams ip;
    if (p.leaf_size > 0) {
      ip.leaf_size = p.leaf_size;
      ip.max_leaf = std::max(ip.max_leaf, 4 * p.leaf_size);
    }
    return std::make_unique<IncrementalIndex>(ip);
  }
  std::string valid;
  for (const auto& n : nn_backend_names()) valid += (valid.empty() ? "" : ", ") + n;
  throw InvalidArgument("unknown nearest-neighbour backend '" + name + "' (valid: " + valid + ")");
}

}  // namespace rescuemap
