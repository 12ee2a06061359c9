#include "core/file.hpp"
#include "core/atomic_file.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <system_error>

#include <unistd.h>

namespace ps {

Expected<std::string> read_file(const std::filesystem::path& path, std::uintmax_t max_bytes) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) {
    return file_error(ErrorKind::io, path.string(), "no such file");
  }
  if (std::filesystem::is_directory(status)) {
    return file_error(ErrorKind::io, path.string(), "is a folder, not a file");
  }
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) {
    return file_error(ErrorKind::io, path.string(), "cannot open: {}", std::strerror(errno));
  }
  std::string contents;
  char buffer[1 << 16];
  for (;;) {
    const std::size_t got = std::fread(buffer, 1, sizeof buffer, file);
    if (got > 0) {
      if (contents.size() + got > max_bytes) {
        std::fclose(file);
        return file_error(ErrorKind::io, path.string(), "larger than the limit of {} bytes", max_bytes);
      }
      contents.append(buffer, got);
    }
    if (got < sizeof buffer) break;
  }
  const bool failed = std::ferror(file) != 0;
  std::fclose(file);
  if (failed) {
    return file_error(ErrorKind::io, path.string(), "read failed");
  }
  return contents;
}

Status write_file_atomically(const std::filesystem::path& path, const std::function<bool(std::FILE*)>& write) {
  auto temp = path;
  temp += fmt::format(".tmp-{}", ::getpid());
  std::FILE* file = std::fopen(temp.c_str(), "wb");
  if (file == nullptr) {
    return file_error(ErrorKind::io, path.string(), "cannot create: {}", std::strerror(errno));
  }
  const bool wrote = write(file);
  const bool flushed = wrote && std::fflush(file) == 0 && ::fsync(::fileno(file)) == 0;
  const int saved_errno = errno;
  const bool closed = std::fclose(file) == 0;
  if (!wrote || !flushed || !closed) {
    std::remove(temp.c_str());
    return file_error(ErrorKind::io, path.string(), "write failed: {}", std::strerror(saved_errno));
  }
  std::error_code ec;
  std::filesystem::rename(temp, path, ec);
  if (ec) {
    std::remove(temp.c_str());
    return file_error(ErrorKind::io, path.string(), "cannot rename into place: {}", ec.message());
  }
  return ok();
}

Status write_file_atomic(const std::filesystem::path& path, std::string_view contents) {
  return write_file_atomically(path, [&](std::FILE* file) {
    return std::fwrite(contents.data(), 1, contents.size(), file) == contents.size();
  });
}

}  // namespace ps
