// A staged CMU clip read for a test: a read failure is a test failure naming why,
// and gives an empty clip so that the test's own checks stop it.
#pragma once

#include <string>

#include <gtest/gtest.h>

#include "io/motion_file.hpp"
#include "support/data.hpp"

namespace ps::test {

inline Clip load_cmu(const std::string& relative) {
  auto clip = read_motion(cmu(relative));
  EXPECT_TRUE(clip) << relative << ": " << clip.error().describe();
  return clip ? std::move(*clip) : Clip{};
}

}  // namespace ps::test
