// Where the benchmarks find the real CMU data ($PUPPETSEARCH_DATA, else the folder
// the build was configured with), and loading it once, outside any timing.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "core/file.hpp"
#include "io/asf_amc.hpp"

namespace ps::bench {

inline std::filesystem::path data_dir() {
  if (const char* env = std::getenv("PUPPETSEARCH_DATA"); env != nullptr && *env != '\0') {
    return env;
  }
  return PUPPETSEARCH_DATA_DIR;
}

// Files with this extension under data_dir()/cmu/<folder>, sorted.
inline std::vector<std::filesystem::path> files(const std::string& folder, const std::string& ext) {
  std::vector<std::filesystem::path> out;
  const auto root = data_dir() / "cmu" / folder;
  if (!std::filesystem::is_directory(root)) return out;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(root)) {
    if (entry.is_regular_file() && entry.path().extension() == ext) out.push_back(entry.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

struct LoadedFile {
  std::filesystem::path path;
  std::string text;
};

inline std::vector<LoadedFile> load(const std::string& folder, const std::string& ext) {
  std::vector<LoadedFile> out;
  for (const auto& path : files(folder, ext)) {
    auto text = read_file(path);
    if (!text) {
      std::fprintf(stderr, "%s\n", text.error().describe().c_str());
      continue;
    }
    out.push_back({path, std::move(*text)});
  }
  return out;
}

// Every staged AMC clip, read once per process.
inline const std::vector<Clip>& staged_amc_clips() {
  static const std::vector<Clip> clips = [] {
    std::vector<Clip> out;
    for (const auto& path : files("asf-amc", ".amc")) {
      auto clip = read_asf_amc(path);
      if (clip) out.push_back(std::move(*clip));
    }
    return out;
  }();
  return clips;
}

inline std::int64_t total_frames(const std::vector<Clip>& clips) {
  std::int64_t frames = 0;
  for (const Clip& clip : clips) frames += clip.frames;
  return frames;
}

}  // namespace ps::bench
