// The error helpers: each builds the same Error a positional construction would, and
// describe() names file, line and column as far as they are known.
#include "core/error.hpp"

#include <gtest/gtest.h>

namespace ps {
namespace {

TEST(Error, FileErrorNamesTheFileAndNoLine) {
  const Error e = file_error(ErrorKind::io, "clips/a.bvh", "cannot open: {}", "denied");
  EXPECT_EQ(e.kind, ErrorKind::io);
  EXPECT_EQ(e.line, 0);
  EXPECT_EQ(e.describe(), "clips/a.bvh: cannot open: denied");
  EXPECT_EQ(exit_code(e.kind), 4);
}

TEST(Error, LocatedErrorNamesLineAndColumn) {
  const Error e = located_error(ErrorKind::unsupported, "a.asf", 12, 7, "dof '{}'", "l");
  EXPECT_EQ(e.describe(), "a.asf:12:7: dof 'l'");
  EXPECT_EQ(exit_code(e.kind), 5);
  EXPECT_EQ(input_error("b.amc", 3, 0, "bad").describe(), "b.amc:3: bad");
}

TEST(Error, WithContextPrefixesAndFillsOnlyAMissingFile) {
  const Error plain = make_error(ErrorKind::bad_input, "corrupt shapes");
  EXPECT_EQ(with_context(plain, "behaviour 12", "x.db").describe(), "x.db: behaviour 12: corrupt shapes");
  const Error located = input_error("a.bvh", 4, 2, "bad channel");
  EXPECT_EQ(with_context(located, "importing", "other.db").describe(), "a.bvh:4:2: importing: bad channel");
  EXPECT_EQ(with_context(plain, "").describe(), "corrupt shapes");
}

}  // namespace
}  // namespace ps
