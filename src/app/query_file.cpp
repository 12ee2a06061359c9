#include "app/query_file.hpp"

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fmt/format.h>

#include "core/atomic_file.hpp"
#include "core/hash.hpp"

namespace ps {

namespace {

// The sections in file order; each starts at a multiple of kAlign.
enum Section : int {
  kBases, kMeans, kHistograms, kRoots, kLaneBases, kLaneProbes, kSampled,
  kSampleOffsets, kRanks, kFeatures, kFeatureOffsets, kSections
};
constexpr std::array<const char*, kSections> kSectionNames = {
    "bases", "means", "histograms", "histogram roots", "lane bases", "lane probes", "sampled frames",
    "sample offsets", "ranks", "features", "feature offsets"};
constexpr std::uint64_t kAlign = 64;
constexpr char kMagic[8] = {'P', 'S', 'Q', 'U', 'E', 'R', 'Y', '\0'};

struct SectionEntry {
  std::uint64_t offset = 0, bytes = 0, checksum = 0;
};

// Written as is: the file is for this machine's byte order (checked by `endian`).
struct Header {
  char magic[8] = {};
  std::uint32_t version = 0;
  std::uint32_t endian = 0x01020304;
  char token[32] = {};
  double feature_fps = 0;
  std::int32_t size = 0, dims = 0, samples = 0, reserved = 0;
  std::uint64_t seed = 0;
  std::uint64_t behaviors = 0;
  std::uint64_t file_bytes = 0;
  std::array<SectionEntry, kSections> sections{};
  std::uint64_t checksum = 0;  // FNV-1a of every byte above
};
static_assert(std::is_trivially_copyable_v<Header>);

std::uint64_t bytes_hash(const void* data, std::size_t size, std::uint64_t hash = kFnvOffset) {
  return fnv1a(std::string_view(static_cast<const char*>(data), size), hash);
}

std::uint64_t header_checksum(const Header& h) { return bytes_hash(&h, offsetof(Header, checksum)); }

// Only the small sections are hashed at open (offsets and ranks: what every accessor
// indexes with); the float arrays are stored with theirs, for a later check.
bool checked_at_open(int s) { return s == kSampleOffsets || s == kRanks || s == kFeatureOffsets; }

template <class T>
std::span<const std::byte> raw(std::span<const T> s) {
  return std::as_bytes(s);
}

std::array<std::span<const std::byte>, kSections> sections_of(const ModelSetArrays& a) {
  std::array<std::span<const std::byte>, kSections> out;
  out[kBases] = raw(a.bases);
  out[kMeans] = raw(a.means);
  out[kHistograms] = raw(a.histograms);
  out[kRoots] = raw(a.roots);
  out[kLaneBases] = raw(a.lane_bases);
  out[kLaneProbes] = raw(a.lane_probes);
  out[kSampled] = raw(a.sampled);
  out[kSampleOffsets] = raw(a.sample_offsets);
  out[kRanks] = raw(a.ranks);
  out[kFeatures] = raw(a.features);
  out[kFeatureOffsets] = raw(a.feature_offsets);
  return out;
}

bool key_matches(const Header& h, const QueryFileKey& key, std::string& why) {
  const std::string token(h.token, strnlen(h.token, sizeof h.token));
  if (token != key.token) {
    why = "it was built from another content of the index";
  } else if (h.behaviors != key.behaviors) {
    why = "its behaviours differ from the index's";
  } else if (h.feature_fps != key.feature_fps) {
    why = "it was built for another frame rate";
  } else if (h.dims != key.subspace_dims || h.samples != key.samples || h.seed != key.seed) {
    why = fmt::format("it was built for subspace dimensions {}, samples {}, seed {} (wanted {}, {}, {})", h.dims,
                      h.samples, h.seed, key.subspace_dims, key.samples, key.seed);
  }
  return why.empty();
}

// A read-only mapping, unmapped when the last set viewing it goes.
struct Mapping {
  void* data = MAP_FAILED;
  std::size_t bytes = 0;
  ~Mapping() {
    if (data != MAP_FAILED) ::munmap(data, bytes);
  }
};

}  // namespace

std::filesystem::path query_file_path(const std::filesystem::path& index) {
  auto out = index;
  out += ".query";
  return out;
}

QueryFileKey query_file_key(std::string token, std::uint64_t behaviors, double feature_fps,
                            const RetrievalSettings& settings) {
  return QueryFileKey{std::move(token), behaviors, feature_fps, settings.subspace_dims, settings.samples,
                      settings.seed};
}

std::uint64_t behaviors_fingerprint(std::span<const BehaviorEntry> behaviors) {
  std::uint64_t hash = kFnvOffset;
  for (const BehaviorEntry& b : behaviors) {
    const std::array<std::int64_t, 5> fields = {b.id, b.clip_id, b.skeleton_id, b.start_frame, b.end_frame};
    hash = bytes_hash(fields.data(), sizeof fields, hash);
  }
  return hash;
}

Status write_query_file(const std::filesystem::path& path, const QueryFileKey& key, const ModelSet& set) {
  if (key.token.empty() || key.token.size() > sizeof(Header::token)) {
    return file_error(ErrorKind::internal, path.string(), "a query file needs a token of 1 to 32 characters");
  }
  const ModelSetArrays arrays = set.arrays();
  const auto sections = sections_of(arrays);
  Header h;
  std::memcpy(h.magic, kMagic, sizeof kMagic);
  h.version = kQueryFileVersion;
  std::memcpy(h.token, key.token.data(), key.token.size());
  h.feature_fps = key.feature_fps;
  h.size = arrays.size;
  h.dims = arrays.dims;
  h.samples = arrays.samples;
  h.seed = arrays.seed;
  h.behaviors = key.behaviors;
  std::uint64_t at = (sizeof(Header) + kAlign - 1) / kAlign * kAlign;
  for (int s = 0; s < kSections; ++s) {
    auto& entry = h.sections[static_cast<std::size_t>(s)];
    entry.offset = at;
    entry.bytes = sections[static_cast<std::size_t>(s)].size();
    entry.checksum = bytes_hash(sections[static_cast<std::size_t>(s)].data(), entry.bytes);
    at = (at + entry.bytes + kAlign - 1) / kAlign * kAlign;
  }
  h.file_bytes = at;
  h.checksum = header_checksum(h);

  static constexpr std::array<char, kAlign> kZeros{};
  return write_file_atomically(path, [&](std::FILE* file) {
    bool wrote = std::fwrite(&h, sizeof h, 1, file) == 1;
    std::uint64_t written = sizeof h;
    for (int s = 0; s < kSections && wrote; ++s) {
      const auto& entry = h.sections[static_cast<std::size_t>(s)];
      wrote = std::fwrite(kZeros.data(), 1, entry.offset - written, file) == entry.offset - written;
      const auto bytes = sections[static_cast<std::size_t>(s)];
      wrote = wrote && (bytes.empty() || std::fwrite(bytes.data(), 1, bytes.size(), file) == bytes.size());
      written = entry.offset + entry.bytes;
    }
    return wrote && std::fwrite(kZeros.data(), 1, h.file_bytes - written, file) == h.file_bytes - written;
  });
}

Expected<ModelSet> open_query_file(const std::filesystem::path& path, const QueryFileKey& key) {
  const std::string file = path.string();
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return file_error(ErrorKind::io, file, "cannot open: {}", std::strerror(errno));
  struct stat info {};
  const bool stated = ::fstat(fd, &info) == 0;
  const auto bytes = stated ? static_cast<std::uint64_t>(info.st_size) : 0;
  auto mapping = std::make_shared<Mapping>();
  if (bytes >= sizeof(Header)) {
    mapping->data = ::mmap(nullptr, bytes, PROT_READ, MAP_SHARED, fd, 0);
    mapping->bytes = bytes;
  }
  const int saved_errno = errno;
  ::close(fd);  // the mapping keeps the file
  if (!stated) return file_error(ErrorKind::io, file, "cannot read: {}", std::strerror(saved_errno));
  if (bytes < sizeof(Header)) return file_error(ErrorKind::bad_input, file, "cut short: {} bytes, no whole header", bytes);
  if (mapping->data == MAP_FAILED) return file_error(ErrorKind::io, file, "cannot map: {}", std::strerror(saved_errno));
  const auto* base = static_cast<const std::byte*>(mapping->data);
  Header h;
  std::memcpy(&h, base, sizeof h);
  if (std::memcmp(h.magic, kMagic, sizeof kMagic) != 0) return file_error(ErrorKind::bad_input, file, "not a query file");
  if (h.version != kQueryFileVersion || h.endian != Header{}.endian) {
    return file_error(ErrorKind::bad_input, file, "query file version {} (this program reads {}) or another byte order",
                      h.version, kQueryFileVersion);
  }
  if (h.checksum != header_checksum(h)) return file_error(ErrorKind::bad_input, file, "damaged: header checksum mismatch");
  if (h.file_bytes != bytes) {
    return file_error(ErrorKind::bad_input, file, "cut short or extended: {} bytes, the header says {}", bytes, h.file_bytes);
  }
  if (std::string why; !key_matches(h, key, why)) return file_error(ErrorKind::bad_input, file, "stale: {}", why);
  std::array<std::span<const std::byte>, kSections> sections;
  for (int s = 0; s < kSections; ++s) {
    const auto& entry = h.sections[static_cast<std::size_t>(s)];
    if (entry.offset % kAlign != 0 || entry.offset > bytes || entry.bytes > bytes - entry.offset) {
      return file_error(ErrorKind::bad_input, file, "damaged: section {} lies outside the file",
                        kSectionNames[static_cast<std::size_t>(s)]);
    }
    sections[static_cast<std::size_t>(s)] = {base + entry.offset, static_cast<std::size_t>(entry.bytes)};
    if (checked_at_open(s) && bytes_hash(base + entry.offset, entry.bytes) != entry.checksum) {
      return file_error(ErrorKind::bad_input, file, "damaged: {} checksum mismatch",
                        kSectionNames[static_cast<std::size_t>(s)]);
    }
  }
  const auto floats = [&](int s) {
    const auto b = sections[static_cast<std::size_t>(s)];
    return std::span<const float>(reinterpret_cast<const float*>(b.data()), b.size() / sizeof(float));
  };
  const auto ints = [&](int s) {
    const auto b = sections[static_cast<std::size_t>(s)];
    return std::span<const std::int32_t>(reinterpret_cast<const std::int32_t*>(b.data()), b.size() / 4);
  };
  const auto offsets = sections[kFeatureOffsets];
  ModelSetArrays arrays{h.size, h.dims, h.samples, h.seed, floats(kBases), floats(kMeans), floats(kHistograms),
                        floats(kRoots), floats(kLaneBases), floats(kLaneProbes), floats(kSampled),
                        ints(kSampleOffsets), ints(kRanks), floats(kFeatures),
                        {reinterpret_cast<const std::int64_t*>(offsets.data()), offsets.size() / 8}};
  auto set = ModelSet::view(arrays, mapping);
  if (!set) return file_error(ErrorKind::bad_input, file, "damaged: {}", set.error().message);
  return set;
}

std::filesystem::path candidate_file_path(const std::filesystem::path& index) {
  std::filesystem::path path = index;
  path += ".candidates";
  return path;
}

Expected<std::shared_ptr<const CandidateIndex>> load_candidates(const std::filesystem::path& index,
                                                                const ModelSet& set,
                                                                const std::optional<QueryFileKey>& key) {
  const CandidateSettings settings;
  // What the file must have been built from: the query file's key and the stage's settings.
  std::string wanted;
  if (key) {
    wanted = fmt::format("{}/{:016x}/{}/{}/{}/{:016x}/frames {} dims {} degree {} ef {} sample {} seed {}", key->token,
                         key->behaviors, key->feature_fps, key->subspace_dims, key->samples, key->seed,
                         settings.frames, settings.dims, settings.graph_degree, settings.build_ef,
                         settings.pca_sample, settings.seed);
  }
  const auto file = candidate_file_path(index);
  if (key) {
    auto opened = CandidateIndex::open(file, wanted, set.size());
    if (opened) return opened;
    if (opened.error().kind != ErrorKind::io) {
      std::fprintf(stderr, "puppetsearch: not using %s; building it again\n", opened.error().describe().c_str());
    }
  }
  std::fprintf(stderr, "puppetsearch: building the candidate index of %d behaviours\n", set.size());
  auto built = CandidateIndex::build(set, settings);
  if (!built) return built.take_error();
  const auto folder = index.has_parent_path() ? index.parent_path() : std::filesystem::path(".");
  if (key && ::access(folder.c_str(), W_OK) == 0) {
    if (auto written = (*built)->write(file, wanted); !written) {
      std::fprintf(stderr, "puppetsearch: %s\n", written.error().describe().c_str());
    }
  }
  return built;
}

}  // namespace ps
