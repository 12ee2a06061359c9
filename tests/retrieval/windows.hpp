// Real CMU clips cut into 3 s windows (features at 30 Hz), used as pseudo-behaviours
// by the retrieval tests. Loaded once per test program.
#pragma once

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "features/body_features.hpp"
#include "features/resample.hpp"
#include "io/motion_file.hpp"
#include "retrieval/model.hpp"
#include "support/data.hpp"

namespace ps::test {

inline const std::vector<FeatureMatrix>& real_windows() {
  static const std::vector<FeatureMatrix> windows = [] {
    // Ten clips of different subjects and activities (exercise, walking, dance, ...).
    const std::vector<std::string> clips = {
        "asf-amc/14/14_06.amc", "asf-amc/13/13_30.amc", "asf-amc/02/02_01.amc",
        "asf-amc/05/05_02.amc", "asf-amc/06/06_12.amc", "asf-amc/09/09_11.amc",
        "asf-amc/10/10_04.amc", "asf-amc/16/16_02.amc", "asf-amc/49/49_03.amc",
        "asf-amc/55/55_01.amc", "asf-amc/93/93_06.amc", "asf-amc/14/14_14.amc"};
    std::vector<FeatureMatrix> out;
    int used = 0;
    for (const std::string& name : clips) {
      if (used == 10) break;
      auto clip = read_motion(cmu(name));
      if (!clip) continue;
      auto extractor = FeatureExtractor::create(clip->skeleton);
      auto resampled = resample(*clip, 30.0);
      if (!extractor || !resampled) continue;
      const FeatureMatrix features = extractor->run(*resampled);
      constexpr int kWindow = 90;  // 3 s at 30 Hz
      int taken = 0;
      for (Eigen::Index first = 0; first + kWindow <= features.rows() && taken < 6; first += kWindow) {
        out.push_back(features.middleRows(first, kWindow));
        ++taken;
      }
      if (taken > 0) ++used;
    }
    return out;
  }();
  return windows;
}

inline std::vector<RetrievalModel> real_models() {
  std::vector<RetrievalModel> models;
  for (const FeatureMatrix& w : real_windows()) models.push_back(make_model(w));
  return models;
}

// The real windows' models as one set with the default settings, built once.
inline const ModelSet& real_set() {
  static const ModelSet set = [] {
    auto built = ModelSet::build(real_models(), {});
    EXPECT_TRUE(built);
    return built ? std::move(*built) : ModelSet{};
  }();
  return set;
}

}  // namespace ps::test
