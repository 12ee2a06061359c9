// Where the tests find the real CMU data: $PUPPETSEARCH_DATA, else the folder the
// build was configured with (../shared/mocap beside the checkout).
#pragma once

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace ps::test {

inline std::filesystem::path data_dir() {
  if (const char* env = std::getenv("PUPPETSEARCH_DATA"); env != nullptr && *env != '\0') {
    return env;
  }
  return PUPPETSEARCH_DATA_DIR;
}

inline std::filesystem::path source_dir() { return PUPPETSEARCH_SOURCE_DIR; }

inline std::filesystem::path cmu(const std::string& relative) {
  return data_dir() / "cmu" / relative;
}

// Every file under the data folder with this extension (".amc", ".bvh", ".asf"),
// sorted, so that tests are deterministic.
inline std::vector<std::filesystem::path> data_files(const std::string& extension) {
  std::vector<std::filesystem::path> files;
  if (!std::filesystem::exists(data_dir())) return files;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(data_dir())) {
    if (entry.is_regular_file() && entry.path().extension() == extension) {
      files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

// The regular, non-hidden files of fuzz/<kind>/<target>/ in the source tree (kind
// "seeds" or "regressions"), sorted; none when the folder is absent.
inline std::vector<std::filesystem::path> fuzz_inputs(const std::string& kind, const std::string& target) {
  const std::filesystem::path folder = source_dir() / "fuzz" / kind / target;
  std::vector<std::filesystem::path> files;
  if (!std::filesystem::is_directory(folder)) return files;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    if (entry.is_regular_file() && entry.path().filename().string().front() != '.') files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace ps::test
