#include "rescuemap/search/factory.hpp"

#include <algorithm>

#include "rescuemap/core/error.hpp"
#include "rescuemap/search/backends/brute_force.hpp"
#include "rescuemap/search/backends/nanoflann_index.hpp"
#if RESCUEMAP_HAVE_ANN
#include "rescuemap/search/backends/ann_index.hpp"
#endif
#if RESCUEMAP_HAVE_FLANN
#include "rescuemap/search/backends/flann_index.hpp"
#endif
#include "rescuemap/search/incremental_index.hpp"
#include "rescuemap/search/kdtree.hpp"

namespace rescuemap {

void SearchParams::validate() const {
  require_in_range("search.leaf_size", leaf_size, 0, 256);
  require_in_range("search.trees", trees, 1, 64);
  require_in_range("search.checks", checks, 1, 1e6);
}

namespace {
bool is_ann(const std::string& name) { return name == "ann" || name == "ann-bd"; }
bool is_flann(const std::string& name) { return name == "flann" || name == "flann-rand"; }
}  // namespace

std::vector<std::string> nn_backend_known_names() {
  return {"brute", "kdtree", "nanoflann", "ann", "ann-bd", "flann", "flann-rand", "incremental"};
}

bool nn_backend_available(const std::string& name) {
  const auto known = nn_backend_known_names();
  if (std::find(known.begin(), known.end(), name) == known.end()) return false;
  if (is_ann(name)) return RESCUEMAP_HAVE_ANN != 0;
  if (is_flann(name)) return RESCUEMAP_HAVE_FLANN != 0;
  return true;
}

std::vector<std::string> nn_backend_names() {
  std::vector<std::string> out;
  for (const auto& n : nn_backend_known_names())
    if (nn_backend_available(n)) out.push_back(n);
  return out;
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
  if ((is_ann(name) || is_flann(name)) && !nn_backend_available(name))
    throw Unavailable("nearest-neighbour backend '" + name + "' is not built into this rescuemap: " +
                      (is_ann(name) ? "ANN (Debian libann-dev)" : "FLANN (Debian libflann-dev)") +
                      " was not found or was switched off when it was configured");
#if RESCUEMAP_HAVE_ANN
  if (is_ann(name)) {
    AnnParams ap;
    ap.bucket_size = leaf(ap.bucket_size);
    return std::make_unique<AnnIndex>(name == "ann" ? AnnIndex::Kind::kKdTree : AnnIndex::Kind::kBdTree, ap);
  }
#endif
#if RESCUEMAP_HAVE_FLANN
  if (is_flann(name)) {
    FlannParams fp;
    fp.leaf_size = leaf(fp.leaf_size);
    fp.trees = p.trees;
    fp.checks = p.checks;
    return std::make_unique<FlannIndex>(name == "flann" ? FlannIndex::Kind::kSingle : FlannIndex::Kind::kRandomized,
                                        fp);
  }
#endif
  if (name == "incremental") {
    IncrementalIndexParams ip;
    if (p.leaf_size > 0) ip.leaf_size = p.leaf_size;
    return std::make_unique<IncrementalIndex>(ip);
  }
  std::string valid;
  for (const auto& n : nn_backend_names()) valid += (valid.empty() ? "" : ", ") + n;
  throw InvalidArgument("unknown nearest-neighbour backend '" + name + "' (valid: " + valid + ")");
}

}  // namespace rescuemap
