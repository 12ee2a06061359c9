// ASF/AMC -> BVH conversion keeps every joint where it was, on every frame.
#include <gtest/gtest.h>

#include "io/asf_amc.hpp"
#include "io/bvh.hpp"
#include "skeleton/kinematics.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

TEST(Conversion, AsfAmcToBvhKeepsJointPositions) {
  for (const char* file : {"asf-amc/02/02_01.amc", "asf-amc/13/13_11.amc", "asf-amc/14/14_06.amc",
                           "asf-amc/49/49_04.amc", "asf-amc/93/93_06.amc"}) {
    const auto amc = read_asf_amc(test::cmu(file));
    ASSERT_TRUE(amc) << amc.error().describe();
    const std::string text = format_bvh(*amc);
    const auto bvh = parse_bvh(text, std::string(file) + ".bvh", ReadOptions{{}, 0.01, {}});
    ASSERT_TRUE(bvh) << bvh.error().describe();
    ASSERT_EQ(bvh->frames, amc->frames);
    EXPECT_NEAR(bvh->fps, amc->fps, 1e-3);
    ASSERT_EQ(bvh->joint_count(), amc->joint_count()) << file;
    const auto a = forward_kinematics(*amc);
    const auto b = forward_kinematics(*bvh);
    std::vector<int> other(amc->joint_count());
    for (int j = 0; j < amc->joint_count(); ++j) {
      const auto found = bvh->skeleton->find(amc->skeleton->joint_name(j));
      ASSERT_TRUE(found.has_value()) << amc->skeleton->joint_name(j);
      other[j] = *found;
    }
    double worst = 0;
    for (int f = 0; f < amc->frames; ++f) {
      for (int j = 0; j < amc->joint_count(); ++j) {
        worst = std::max(worst, (a.position(f, j) - b.position(f, other[j])).norm());
      }
    }
    EXPECT_LT(worst, 1e-4) << file;
  }
}

}  // namespace
}  // namespace ps
