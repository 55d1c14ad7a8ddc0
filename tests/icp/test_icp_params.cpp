// IcpParams::validate() checks the ranges through the schema (icp_schema.hpp), so
// a refusal names the field and the range a profile shows; only the cross-field
// rules and max_dist > 0 for the loop itself (0 = adaptive is the mapper's) are
// written out by hand.
#include <string>

#include <gtest/gtest.h>

#include "common/schema_ranges.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/icp/icp_params.hpp"
#include "rescuemap/icp/icp_schema.hpp"

namespace rescuemap::icp_params_tests {

std::string refusal_of(const IcpParams& p) {
  try {
    p.validate();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "accepted";
}

TEST(IcpParams, RangesComeFromTheSchema) {
  IcpParams p;
  p.kernel_scale = 1e-12;
  EXPECT_NE(refusal_of(p).find("kernel_scale = 1e-12 is out of range [1e-9, 1e6] or 0 = estimated (m)"),
            std::string::npos)
      << refusal_of(p);
  p = IcpParams{};
  p.relative_mse = 2.0;
  EXPECT_NE(refusal_of(p).find("relative_mse = 2 is out of range [0, 1]"), std::string::npos) << refusal_of(p);
  p = IcpParams{};
  p.max_dist = 0.0;  // in the schema's range (the mapper's "adaptive"), not for the loop
  EXPECT_NE(refusal_of(p).find("max_dist = 0 is out of range (0, 1e6]"), std::string::npos) << refusal_of(p);
  p = IcpParams{};
  p.max_dist = 0.2;
  p.min_dist = 0.3;  // each in its range: the cross-field rule
  EXPECT_NE(refusal_of(p).find("min_dist = 0.3 is out of range [0, 0.2]"), std::string::npos) << refusal_of(p);
  p = IcpParams{};
  p.threads = 0;  // not a profile key: checked by hand
  EXPECT_NE(refusal_of(p).find("threads"), std::string::npos);
  // Every ranged key: a value beyond either end is refused naming the key.
  int checked = 0;
  testing::for_each_value_beyond_range(icp_schema(), IcpParams{}, [&](const config::Field& f, const IcpParams& q) {
    EXPECT_NE(refusal_of(q).find(f.key + " = "), std::string::npos) << f.key << ": " << refusal_of(q);
    ++checked;
  });
  EXPECT_GE(checked, 15);  // 9 ranged keys, two ends each (less the ends at infinity)
  EXPECT_EQ(refusal_of(IcpParams{}), "accepted");
}

}  // namespace rescuemap::icp_params_tests
