// Hostile files and options (issue #20): each is built here from a staged CMU BVH
// and must give a clear error and exit status, never an abort, a huge allocation or
// a write over the input.
#include <gtest/gtest.h>

#include <functional>

#include "cli/cli_with_index.hpp"

namespace ps::test {
namespace {

// The smallest staged BVH (172 KB, 09_03: run).
fs::path small_bvh() { return cmu("bvh-daz/09/09_03.bvh"); }

std::string quote(const fs::path& path) { return "'" + path.string() + "'"; }

class HostileInput : public CliWithIndex {
 protected:
  // small_bvh() with `edit` applied to its text, written as dir_/name.
  fs::path edited(const std::string& name, const std::function<void(std::string&)>& edit) {
    auto text = read_file(small_bvh());
    EXPECT_TRUE(text) << text.error().describe();
    std::string body = text ? *text : std::string();
    edit(body);
    const fs::path path = dir_ / name;
    EXPECT_TRUE(write_file_atomic(path, body));
    return path;
  }
  static void replace_line(std::string& text, const std::string& starting, const std::string& by) {
    const auto at = text.find(starting);
    ASSERT_NE(at, std::string::npos) << starting;
    text.replace(at, text.find('\n', at) - at, by);
  }
  static int line_of(const std::string& text, const std::string& needle) {
    const auto at = text.find(needle);
    return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
  }
};

// "Frame Time: 1e308" aborted import and query --example in resample (an infinite
// frame count cast to int); "Frame Time: 100" cost 1.1 GB. Now every command stops at
// the reader, naming the line and column.
TEST_F(HostileInput, FrameTimeOutsideTheLimitsIsALocatedError) {
  const auto text = read_file(small_bvh());
  ASSERT_TRUE(text);
  const int line = line_of(*text, "Frame Time:");
  int n = 0;
  for (const std::string time : {"1e308", "100", "1e-308"}) {
    SCOPED_TRACE(time);
    const fs::path file = edited("time" + std::to_string(n++) + ".bvh",
                                 [&](std::string& t) { replace_line(t, "Frame Time:", "Frame Time: " + time); });
    const std::string where = file.string() + ":" + std::to_string(line) + ":13: frame time";
    for (const std::string& command :
         {"info " + quote(file), "info --json " + quote(file),
          "convert " + quote(file) + " " + quote(dir_ / "out.bvh"),
          "import -q --db " + quote(dir_ / "t.db") + " " + quote(file)}) {
      const CliRun r = run(command);
      EXPECT_EQ(r.status, 3) << command << ": " << r.err;
      EXPECT_NE(r.err.find(where), std::string::npos) << command << ": " << r.err;
      EXPECT_NE(r.err.find("outside 0.0001 to 10 s"), std::string::npos) << r.err;
    }
  }
  EXPECT_FALSE(fs::exists(dir_ / "out.bvh"));
  // query --example reads the example as import does.
  const std::string db = index_14_06();
  const CliRun query = run("query --db " + db + " --example " + quote(dir_ / "time0.bvh"));
  EXPECT_EQ(query.status, 3) << query.err;
  EXPECT_NE(query.err.find("outside 0.0001 to 10 s"), std::string::npos) << query.err;
}

// A Latin-1 joint name made import and info --json abort (nlohmann type_error.316).
TEST_F(HostileInput, JointNameThatIsNotUtf8IsALocatedError) {
  const fs::path file = edited("latin1.bvh", [](std::string& t) { replace_line(t, "  JOINT abdomen", "  JOINT \xD6il_gauche"); });
  for (const std::string& command :
       {"info --json " + quote(file), "import -q --db " + quote(dir_ / "t.db") + " " + quote(file)}) {
    const CliRun r = run(command);
    EXPECT_EQ(r.status, 3) << command << ": " << r.err;
    EXPECT_NE(r.err.find(file.string() + ":6:9: joint name '\\xD6il_gauche' is not UTF-8"), std::string::npos)
        << command << ": " << r.err;
  }
}

// A path that is not UTF-8 is fine to read; every JSON output prints it (with U+FFFD),
// also from an index that stores it as it is.
TEST_F(HostileInput, PathThatIsNotUtf8StillPrintsAsJson) {
  const fs::path file = dir_ / "caf\xE9.bvh";
  fs::copy_file(small_bvh(), file);
  const CliRun info = run("info --json " + quote(file));
  ASSERT_EQ(info.status, 0) << info.err;
  const auto described = nlohmann::json::parse(info.out);
  EXPECT_EQ(described["skeleton"], "caf\xEF\xBF\xBD");
  EXPECT_NE(described["path"].get<std::string>().find("caf\xEF\xBF\xBD.bvh"), std::string::npos);

  const std::string db = (dir_ / "t.db").string();
  const CliRun import = run("import -q --db " + db + " " + quote(file));
  ASSERT_EQ(import.status, 0) << import.err;
  const auto listed = behaviors(db);
  ASSERT_FALSE(listed.empty());
  const CliRun query = run("query --json --db " + db + " --example " + quote(file));
  ASSERT_EQ(query.status, 0) << query.err;
  const auto hits = nlohmann::json::parse(query.out);
  EXPECT_FALSE(hits.empty());
  EXPECT_NE(query.out.find("caf\xEF\xBF\xBD.bvh"), std::string::npos) << query.out.substr(0, 400);
}

// A Latin-1 line in --descriptions made import abort; now it is refused by line.
TEST_F(HostileInput, DescriptionLineThatIsNotUtf8IsALocatedError) {
  const fs::path descriptions = dir_ / "descriptions.tsv";
  ASSERT_TRUE(write_file_atomic(descriptions, "09_02\trun\n09_03\tcourse \xE0 pied\n"));
  const CliRun r = run("import -q --db " + quote(dir_ / "t.db") + " --descriptions " + quote(descriptions) + " " +
                       quote(small_bvh()));
  EXPECT_EQ(r.status, 3) << r.err;
  EXPECT_NE(r.err.find(descriptions.string() + ":2:14: byte 0xE0 is not UTF-8"), std::string::npos) << r.err;
}

// convert X.bvh X.bvh replaced its own input; any spelling of the same file is refused.
TEST_F(HostileInput, ConvertRefusesToOverwriteItsInput) {
  const fs::path file = dir_ / "clip.bvh";
  fs::copy_file(small_bvh(), file);
  fs::create_symlink(file, dir_ / "link.bvh");
  fs::create_directories(dir_ / "sub");
  const auto size = fs::file_size(file);
  for (const fs::path& out : {file, dir_ / "link.bvh", dir_ / "sub" / ".." / "clip.bvh"}) {
    const CliRun r = run("convert " + quote(file) + " " + quote(out) + " --range 0:10");
    EXPECT_EQ(r.status, 2) << out << ": " << r.err;
    EXPECT_NE(r.err.find("refusing to overwrite"), std::string::npos) << r.err;
  }
  const CliRun via_link = run("convert " + quote(dir_ / "link.bvh") + " " + quote(file) + " --range 0:10");
  EXPECT_EQ(via_link.status, 2) << via_link.err;
  EXPECT_EQ(fs::file_size(file), size);
  // Another file is fine.
  EXPECT_EQ(run("convert " + quote(file) + " " + quote(dir_ / "other.bvh") + " --range 0:10").status, 0);
}

// export --force may not write over a source clip: here a second indexed clip is named
// like the file the first one's behaviour exports to.
TEST_F(HostileInput, ExportForceDoesNotOverwriteASourceClip) {
  const std::string db = (dir_ / "t.db").string();
  fs::create_directories(dir_ / "a");
  fs::copy_file(small_bvh(), dir_ / "a" / "09_03.bvh");
  ASSERT_EQ(run("import -q --db " + db + " " + quote(dir_ / "a" / "09_03.bvh")).status, 0);
  const auto first = behaviors(db).at(0);
  const std::string name = "09_03_" + std::to_string(first["start_frame"].get<int>()) + "-" +
                           std::to_string(first["end_frame"].get<int>()) + ".bvh";
  fs::create_directories(dir_ / "out");
  const fs::path other = dir_ / "out" / name;
  fs::copy_file(small_bvh(), other);
  ASSERT_EQ(run("import -q --db " + db + " " + quote(other)).status, 0);
  const auto size = fs::file_size(other);
  const CliRun r = run("export --db " + db + " --force -o " + quote(dir_ / "out") + " " +
                       std::to_string(first["id"].get<long long>()));
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("refusing to overwrite"), std::string::npos) << r.err;
  EXPECT_EQ(fs::file_size(other), size);
}

// --fps nan was ignored by convert and stored by import (breaking every later import);
// no floating-point option takes a value that is not finite.
TEST_F(HostileInput, OptionsRejectNumbersThatAreNotFinite) {
  const std::string in = quote(small_bvh());
  const std::string out = quote(dir_ / "out.bvh");
  const std::string db = quote(dir_ / "t.db");
  for (const std::string& command :
       {"convert " + in + " " + out + " --fps nan", "convert " + in + " " + out + " --fps inf",
        "convert " + in + " " + out + " --fps 0.01", "import -q --db " + db + " --fps nan " + in,
        "import -q --db " + db + " --segment-window nan " + in, "info --bvh-unit nan " + in}) {
    const CliRun r = run(command);
    EXPECT_EQ(r.status, 2) << command << ": " << r.err;
    EXPECT_FALSE(r.err.empty()) << command;
  }
  EXPECT_NE(run("convert " + in + " " + out + " --fps nan").err.find("must be a finite number, got 'nan'"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "out.bvh"));
  EXPECT_FALSE(fs::exists(dir_ / "t.db"));
}

}  // namespace
}  // namespace ps::test
