// `bench`'s start-up rows: what a process pays before its first answer when the set
// comes from the precomputed query file (app/query_file.hpp). The set is written to a
// scratch query file, its pages dropped from the page cache (posix_fadvise, no root
// needed), then mapped, queried once and queried again; resident memory is the
// process's VmRSS growth from just before the open (mapped pages a query touched
// count in it).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "app/query.hpp"
#include "core/error.hpp"

namespace ps {

struct OpenRow {
  std::string method;
  bool cold = true;  // the file's pages dropped from the page cache before the open
  int behaviors = 0;
  double file_mb = 0;
  double open_ms = 0;         // mapping and checking the file, cold
  double first_query_ms = 0;  // the first query after it: take file to top 10
  double warm_query_ms = 0;   // median of the next ones (other takes)
  double rss_open_mb = 0, rss_first_mb = 0, rss_warm_mb = 0;  // VmRSS growth since before the open
};

// The rows for `set` (the index's or a grown one) with `methods` (default msm and
// dspm-pca), querying with `takes` through `index`'s query skeleton; the scratch file
// goes in `scratch` and is removed.
Expected<std::vector<OpenRow>> time_open(const LoadedIndex& index, const ModelSet& set,
                                         const std::vector<std::filesystem::path>& takes,
                                         const std::vector<std::string>& methods, const RetrievalSettings& settings,
                                         const std::filesystem::path& scratch);

// The process's resident and peak resident memory, MB (VmRSS, VmHWM of /proc/self/status).
double resident_mb();
double peak_resident_mb();
// Drops a file's pages from the page cache, so that the next read comes from the disk.
Status drop_cached_pages(const std::filesystem::path& path);

std::string open_table(const std::vector<OpenRow>& rows);

}  // namespace ps
