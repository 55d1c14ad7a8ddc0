#include "rescuemap/search/factory.hpp"

#include <algorithm>
#include <stdexcept>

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
#include "rescuemap/search/search_schema.hpp"

namespace rescuemap {

// The ranges are the schema's (search_schema.hpp), named as a map profile spells them.
void SearchParams::validate() const { config::check(search_schema(), *this, "search."); }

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

void require_nn_backend(const std::string& name) {
  if (nn_backend_available(name)) return;
  if (is_ann(name) || is_flann(name))
    throw Unavailable("nearest-neighbour backend '" + name + "' is not built into this rescuemap: " +
                      (is_ann(name) ? "ANN (Debian libann-dev)" : "FLANN (Debian libflann-dev)") +
                      " was not found or was switched off when it was configured");
  std::string valid;
  for (const auto& n : nn_backend_names()) valid += (valid.empty() ? "" : ", ") + n;
  throw InvalidArgument("unknown nearest-neighbour backend '" + name + "' (valid: " + valid + ")");
}

IncrementalIndexParams incremental_index_params(const SearchParams& p) {
  IncrementalIndexParams ip;
  if (p.leaf_size > 0) ip.leaf_size = p.leaf_size;
  return ip;
}

std::unique_ptr<NearestNeighborIndex> make_nn_index(const std::string& name, const SearchParams& p) {
  p.validate();
  require_nn_backend(name);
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
  if (name == "incremental") return std::make_unique<IncrementalIndex>(incremental_index_params(p));
  throw std::logic_error("make_nn_index: backend '" + name + "' passed require_nn_backend but has no constructor");
}

}  // namespace rescuemap
