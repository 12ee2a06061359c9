#include "io/motion_file.hpp"

#include <algorithm>
#include <cctype>

#include "io/asf_amc.hpp"
#include "io/bvh.hpp"

namespace ps {

Expected<Clip> read_motion(const std::filesystem::path& path, const ReadOptions& options) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".bvh") return read_bvh(path, options);
  if (ext == ".amc") return read_asf_amc(path, options);
  return file_error(ErrorKind::unsupported, path.string(), "unknown motion format '{}' (expected .bvh or .amc)", ext);
}

}  // namespace ps
