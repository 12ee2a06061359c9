// Writing a file so that a failure never leaves it half-written: the contents go to a
// temporary file beside it, are flushed to disk, then renamed over it.
#pragma once

#include <cstdio>
#include <filesystem>
#include <functional>

#include "core/error.hpp"

namespace ps {

// `write` puts the contents into the open temporary file and returns whether every
// write succeeded. On any failure the temporary file is removed and `path` is as it
// was; the error names `path`.
Status write_file_atomically(const std::filesystem::path& path, const std::function<bool(std::FILE*)>& write);

}  // namespace ps
