// `query --help` says what its defaults mean: no CLI11 flag internals, the seed as the
// fixed constant it is, the defaults the web page is also given.
#include <gtest/gtest.h>

#include "cli/run_cli.hpp"

namespace ps {
namespace {

TEST(QueryHelp, DefaultsReadAsTheyMean) {
  const CliRun help = run("query --help");
  ASSERT_EQ(help.status, 0) << help.err;
  EXPECT_EQ(help.out.find("{false}"), std::string::npos) << help.out;
  EXPECT_EQ(help.out.find("{true}"), std::string::npos) << help.out;
  EXPECT_EQ(help.out.find("1592614637"), std::string::npos) << help.out;  // the seed in decimal
  EXPECT_NE(help.out.find("0x5eed5eed"), std::string::npos) << help.out;
  EXPECT_NE(help.out.find("--no-jvh"), std::string::npos) << help.out;
  EXPECT_NE(help.out.find("auto (by how much each moved; the default)"), std::string::npos) << help.out;
}

TEST(QueryHelp, TheJvhSwitchTurnsItOff) {
  // Unknown index: the usage is accepted, and it is the index that is missing (exit 4).
  const CliRun run_off = run("query --db /nonexistent/index.db --take x.take.csv --no-jvh");
  EXPECT_EQ(run_off.status, 4) << run_off.err;
  EXPECT_NE(run_off.err.find("no such index"), std::string::npos) << run_off.err;
}

}  // namespace
}  // namespace ps
