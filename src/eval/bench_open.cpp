#include "eval/bench_open.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>

#include <fcntl.h>
#include <unistd.h>

#include <fmt/format.h>

#include "app/query_file.hpp"
#include "eval/measure.hpp"
#include "retrieval/metric.hpp"
#include "retrieval/rank.hpp"

namespace ps {

namespace {

using Clock = std::chrono::steady_clock;

double status_mb(const char* field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::string key = std::string(field) + ":";
  while (std::getline(in, line)) {
    if (line.rfind(key, 0) == 0) return std::strtod(line.c_str() + key.size(), nullptr) / 1024.0;  // kB
  }
  return 0;
}

}  // namespace

double resident_mb() { return status_mb("VmRSS"); }
double peak_resident_mb() { return status_mb("VmHWM"); }

Status drop_cached_pages(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return file_error(ErrorKind::io, path.string(), "cannot open: {}", std::strerror(errno));
  const int failed = ::posix_fadvise(fd, 0, 0, POSIX_FADV_DONTNEED);
  ::close(fd);
  if (failed != 0) return file_error(ErrorKind::io, path.string(), "cannot drop cached pages: {}", std::strerror(failed));
  return ok();
}

Expected<std::vector<OpenRow>> time_open(const LoadedIndex& index, const ModelSet& set,
                                         const std::vector<std::filesystem::path>& takes,
                                         const std::vector<std::string>& methods, const RetrievalSettings& settings,
                                         const std::filesystem::path& scratch) {
  if (takes.empty()) return make_error(ErrorKind::usage, "the benchmark needs at least one take");
  const auto file = scratch / fmt::format("bench-{}.query", ::getpid());
  const QueryFileKey key = query_file_key("bench", 0, index.feature_fps, settings);
  struct Removed {  // however the rows end
    std::filesystem::path path;
    ~Removed() {
      std::error_code ignored;
      std::filesystem::remove(path, ignored);
    }
  } removed{file};
  if (auto written = write_query_file(file, key, set); !written) return written.take_error();
  std::error_code ec;
  const double file_mb = static_cast<double>(std::filesystem::file_size(file, ec)) / 1e6;
  std::vector<OpenRow> rows;
  const std::vector<std::string> wanted = methods.empty() ? std::vector<std::string>{"msm", "dspm-pca"} : methods;
  for (const auto& method : wanted) {
    auto metric = make_metric(method, settings);
    if (!metric) return metric.take_error();
    if (method.find("gplvm") != std::string::npos) continue;  // the file holds no GP-LVM models
    // Cold (a file no process read lately), then cached (the next process's start: the
    // pages in the page cache, but a new mapping).
    for (const bool cold : {true, false}) {
      if (cold) {
        if (auto dropped = drop_cached_pages(file); !dropped) return dropped.take_error();
      }
      OpenRow row{method, cold, set.size(), file_mb};
      const double rss_before = resident_mb();
      auto start = Clock::now();
      auto mapped = open_query_file(file, key);
      if (!mapped) return mapped.take_error();
      row.open_ms = ms_since(start);
      row.rss_open_mb = resident_mb() - rss_before;
      RankOptions options;
      options.top_n = 10;
      auto query = [&](std::size_t q) -> Expected<double> {
        const auto begin = Clock::now();
        auto features = take_features(index, takes[q % takes.size()]);
        if (!features) return features.take_error();
        auto ranked = rank(make_model(std::move(*features)), *mapped, **metric, options);
        if (!ranked) return ranked.take_error();
        return ms_since(begin);
      };
      auto first = query(0);
      if (!first) return first.take_error();
      row.first_query_ms = *first;
      row.rss_first_mb = resident_mb() - rss_before;
      std::vector<double> warm;
      for (std::size_t q = 1; q <= 5; ++q) {
        auto ms = query(q);
        if (!ms) return ms.take_error();
        warm.push_back(*ms);
      }
      row.warm_query_ms = median(warm);
      row.rss_warm_mb = resident_mb() - rss_before;
      rows.push_back(row);
    }
  }
  return rows;
}

std::string open_table(const std::vector<OpenRow>& rows) {
  std::string out =
      "Start-up from the query file, with its pages dropped from the page cache first (cold) or left there by the "
      "previous row (cached, as the next process finds them); resident: VmRSS growth since before the open:\n\n"
      "| method | pages | behaviours | file MB | open ms | first query ms | open + first ms | warm query ms | resident MB after "
      "open / first / warm |\n|---|---|---:|---:|---:|---:|---:|---:|---|\n";
  for (const auto& r : rows) {
    out += fmt::format("| {} | {} | {} | {:.1f} | {:.2f} | {:.2f} | {:.2f} | {:.2f} | {:.1f} / {:.1f} / {:.1f} |\n", r.method,
                       r.cold ? "cold" : "cached", r.behaviors, r.file_mb, r.open_ms, r.first_query_ms, r.open_ms + r.first_query_ms,
                       r.warm_query_ms, r.rss_open_mb, r.rss_first_mb, r.rss_warm_mb);
  }
  return out;
}

}  // namespace ps
