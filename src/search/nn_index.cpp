#include "rescuemap/search/nn_index.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/parallel.hpp"
#include "rescuemap/search/detail/checks.hpp"

namespace rescuemap {

void NearestNeighborIndex::nearest_batch(std::span<const Point3f> queries, float max_dist,
                                         std::span<Neighbor> out, int threads) const {
  if (out.size() != queries.size())
    throw InvalidArgument("nearest_batch: output size " + std::to_string(out.size()) + " != " +
                          std::to_string(queries.size()) + " queries");
  require_in_range("threads", threads, 1, 1024);
  auto run = [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) out[i] = nearest(queries[i], max_dist);
  };
  for_each_range(threads, queries.size(), 1024, run);
}

void NearestNeighborIndex::nearest_batch_hinted(std::span<const Point3f> queries,
                                                std::span<const std::uint32_t> hints, float max_dist,
                                                std::span<Neighbor> out, int threads) const {
  detail::check_hints(name().c_str(), hints.size(), queries.size());
  nearest_batch(queries, max_dist, out, threads);
}

}  // namespace rescuemap
