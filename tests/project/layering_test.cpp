// The module layering of the README's layout: each src/ module may include, and link,
// only modules of a lower tier. Checked on the real tree, and on a small tree made
// here that breaks each rule once, so the check is known to fail when it should.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

namespace {

namespace fs = std::filesystem;

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// module -> tier, from the README's lines "src/<module>  <tier>  <what it is>".
std::map<std::string, int> tiers_of(const fs::path& readme) {
  std::map<std::string, int> tiers;
  std::istringstream lines(read_text(readme));
  const std::regex row(R"(^src/([a-z_]+)\s+(\d+)\s)");
  for (std::string line; std::getline(lines, line);) {
    std::smatch m;
    if (std::regex_search(line, m, row)) tiers[m[1]] = std::stoi(m[2]);
  }
  return tiers;
}

// "src/x/file.cpp:12: ".
std::string fmt_location(const fs::path& file, const fs::path& root, int line) {
  return fs::relative(file, root).string() + ":" + std::to_string(line) + ": ";
}

// Every breach of the layering under `root` (a checkout: README.md and src/), one
// message each naming the file and line.
std::vector<std::string> layering_violations(const fs::path& root) {
  std::vector<std::string> out;
  const auto tiers = tiers_of(root / "README.md");
  if (tiers.empty()) return {"README.md: no layout rows \"src/<module>  <tier>\""};
  std::map<std::string, std::set<std::string>> included;  // module -> modules it includes
  const std::regex include_line(R"(^\s*#\s*include\s+"([a-z_]+)/)");
  const std::regex link_token(R"(\bps_([a-z_]+)\b)");
  for (const auto& dir : fs::directory_iterator(root / "src")) {
    if (!dir.is_directory()) continue;
    const std::string module = dir.path().filename().string();
    const auto own = tiers.find(module);
    if (own == tiers.end()) {
      out.push_back("src/" + module + ": not in the README's layout");
      continue;
    }
    for (const auto& file : fs::directory_iterator(dir.path())) {
      const auto ext = file.path().extension();
      if (ext != ".cpp" && ext != ".hpp" && ext != ".h") continue;
      std::istringstream lines(read_text(file.path()));
      int number = 0;
      for (std::string line; std::getline(lines, line);) {
        ++number;
        std::smatch m;
        if (!std::regex_search(line, m, include_line)) continue;
        const std::string target = m[1];
        const auto other = tiers.find(target);
        if (other == tiers.end()) continue;  // not a module (a library's own folder)
        included[module].insert(target);
        if (target != module && other->second >= own->second) {
          out.push_back(fmt_location(file.path(), root, number) + module + " (tier " +
                        std::to_string(own->second) + ") includes " + target + " (tier " +
                        std::to_string(other->second) + ")");
        }
      }
    }
    const fs::path cmake = dir.path() / "CMakeLists.txt";
    if (!fs::exists(cmake) || module == "cli") continue;  // cli: the program, checked by includes
    const std::string text = read_text(cmake);
    for (std::sregex_iterator it(text.begin(), text.end(), link_token), end; it != end; ++it) {
      const std::string target = (*it)[1];
      if (target == module || !tiers.count(target)) continue;
      if (tiers.at(target) >= own->second) {
        out.push_back("src/" + module + "/CMakeLists.txt: links ps_" + target + " of tier " +
                      std::to_string(tiers.at(target)) + " or higher");
      } else if (!included[module].count(target)) {
        out.push_back("src/" + module + "/CMakeLists.txt: links ps_" + target +
                      ", which none of its files includes (a stale link)");
      }
    }
  }
  return out;
}

}  // namespace

TEST(Layering, TheReadmeNamesEveryModuleWithATier) {
  const auto tiers = tiers_of(fs::path(PUPPETSEARCH_SOURCE_DIR) / "README.md");
  for (const auto& dir : fs::directory_iterator(fs::path(PUPPETSEARCH_SOURCE_DIR) / "src")) {
    if (dir.is_directory()) EXPECT_TRUE(tiers.count(dir.path().filename().string())) << dir.path();
  }
  EXPECT_EQ(tiers.at("core"), 0);
  EXPECT_LT(tiers.at("retrieval"), tiers.at("app"));
  EXPECT_LT(tiers.at("app"), tiers.at("cli"));
}

TEST(Layering, NoModuleIncludesOrLinksOneAtItsTierOrAbove) {
  const auto violations = layering_violations(PUPPETSEARCH_SOURCE_DIR);
  std::string all;
  for (const auto& v : violations) all += v + "\n";
  EXPECT_TRUE(violations.empty()) << all;
}

TEST(Layering, AnUpwardIncludeAndAStaleLinkAreFound) {
  const fs::path root = fs::temp_directory_path() / ("ps_layering_" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root / "src/core");
  fs::create_directories(root / "src/index");
  fs::create_directories(root / "src/segment");
  std::ofstream(root / "README.md") << "```\nsrc/core      0  base\nsrc/segment   4  cuts\n"
                                       "src/index     5  store\n```\n";
  std::ofstream(root / "src/core/error.hpp") << "#pragma once\n#include \"index/index.hpp\"\n";
  std::ofstream(root / "src/index/index.cpp") << "#include \"core/error.hpp\"\n";
  std::ofstream(root / "src/index/CMakeLists.txt") << "puppetsearch_module(index ps_core ps_segment)\n";
  const auto violations = layering_violations(root);
  fs::remove_all(root);
  ASSERT_EQ(violations.size(), 2u);
  const auto found = [&](const std::string& text) {
    return std::any_of(violations.begin(), violations.end(),
                       [&](const std::string& v) { return v.find(text) != std::string::npos; });
  };
  EXPECT_TRUE(found("src/core/error.hpp:2: core (tier 0) includes index (tier 5)")) << violations[0];
  EXPECT_TRUE(found("src/index/CMakeLists.txt: links ps_segment, which none of its files includes"))
      << violations[1];
}
