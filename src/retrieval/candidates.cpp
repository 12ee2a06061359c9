#include "retrieval/candidates.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>

#include <Eigen/Eigenvalues>
#include <hnswlib/hnswlib.h>

#include "core/file.hpp"
#include "core/hash.hpp"

namespace ps {

// hnswlib's header defines functions that are not inline, so one translation unit
// only may include it: this one builds the index, searches it, and writes and reads
// its files.
struct CandidateIndex::Graph {
  explicit Graph(int dims) : space(static_cast<std::size_t>(dims)) {}
  hnswlib::L2Space space;
  std::unique_ptr<hnswlib::HierarchicalNSW<float>> hnsw;
};

namespace {

// The frames of `features` at `frames` evenly spaced times (the middle of each of
// `frames` equal spans), one after another, over sqrt(frames): squared distances are
// then mean squared frame distances.
Eigen::VectorXf raw_embedding(const Eigen::Ref<const FeatureMatrix>& features, int frames) {
  Eigen::VectorXf raw(frames * kFeatureDims);
  const auto rows = static_cast<std::int64_t>(features.rows());
  const float scale = 1.0f / std::sqrt(static_cast<float>(frames));
  for (int f = 0; f < frames; ++f) {
    const auto row = std::min<std::int64_t>(rows - 1, (2 * f + 1) * rows / (2 * frames));
    raw.segment(f * kFeatureDims, kFeatureDims) = scale * features.row(static_cast<Eigen::Index>(row)).transpose();
  }
  return raw;
}

}  // namespace

CandidateIndex::~CandidateIndex() = default;

Status CandidateSettings::validate() const {
  if (frames < 1 || frames > 256) return make_error(ErrorKind::usage, "candidate frames must be in [1, 256], got {}", frames);
  if (dims < 1 || dims > frames * kFeatureDims) {
    return make_error(ErrorKind::usage, "candidate dims must be in [1, {}] for {} frames, got {}", frames * kFeatureDims,
                      frames, dims);
  }
  if (graph_degree < 2 || graph_degree > 256) {
    return make_error(ErrorKind::usage, "candidate graph degree must be in [2, 256], got {}", graph_degree);
  }
  if (build_ef < 1) return make_error(ErrorKind::usage, "candidate build ef must be at least 1, got {}", build_ef);
  if (pca_sample < 2) return make_error(ErrorKind::usage, "candidate PCA sample must be at least 2, got {}", pca_sample);
  return ok();
}

int default_candidate_count(int behaviors) { return std::max(2048, behaviors / 25); }

Expected<std::shared_ptr<const CandidateIndex>> CandidateIndex::build(const ModelSet& set,
                                                                      const CandidateSettings& settings) {
  if (auto valid = settings.validate(); !valid) return valid.take_error();
  if (set.size() < 1) return make_error(ErrorKind::usage, "a candidate index needs at least one behaviour");
  std::shared_ptr<CandidateIndex> index(new CandidateIndex());
  index->size_ = set.size();
  index->frames_ = settings.frames;

  // The reduction: the principal directions of a sample evenly spread over the set.
  const int samples = std::min(set.size(), settings.pca_sample);
  Eigen::MatrixXf sample(settings.frames * kFeatureDims, samples);
  for (int s = 0; s < samples; ++s) {
    const auto b = static_cast<int>(static_cast<std::int64_t>(s) * set.size() / samples);
    sample.col(s) = raw_embedding(set.model(b).features, settings.frames);
  }
  index->raw_mean_ = sample.rowwise().mean();
  sample.colwise() -= index->raw_mean_;
  const Eigen::MatrixXd covariance = (sample * sample.transpose()).cast<double>() / static_cast<double>(samples);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(covariance);
  if (solver.info() != Eigen::Success) return make_error(ErrorKind::internal, "the candidate embedding's PCA failed");
  index->reduce_ = solver.eigenvectors().rightCols(settings.dims).rowwise().reverse().cast<float>();

  // The graph, one behaviour after another (deterministic).
  index->graph_ = std::make_unique<Graph>(settings.dims);
  index->graph_->hnsw = std::make_unique<hnswlib::HierarchicalNSW<float>>(
      &index->graph_->space, static_cast<std::size_t>(set.size()), static_cast<std::size_t>(settings.graph_degree),
      static_cast<std::size_t>(settings.build_ef), static_cast<std::size_t>(settings.seed));
  for (int b = 0; b < set.size(); ++b) {
    const Eigen::VectorXf point = index->embed(set, b);
    index->graph_->hnsw->addPoint(point.data(), static_cast<hnswlib::labeltype>(b));
  }
  return std::shared_ptr<const CandidateIndex>(std::move(index));
}

Eigen::VectorXf CandidateIndex::reduce(const Eigen::VectorXf& raw) const {
  return reduce_.transpose() * (raw - raw_mean_);
}

Eigen::VectorXf CandidateIndex::embed(const ModelSet& set, int b) const {
  return reduce(raw_embedding(set.model(b).features, frames_));
}

Eigen::VectorXf CandidateIndex::embed(const RetrievalModel& query) const {
  return reduce(raw_embedding(query.features, frames_));
}

std::vector<int> CandidateIndex::nearest(const RetrievalModel& query, int count) const {
  return nearest(std::span<const RetrievalModel>(&query, 1), count);
}

std::vector<int> CandidateIndex::nearest(std::span<const RetrievalModel> queries, int count) const {
  std::vector<int> out;
  if (count >= size_) {
    out.resize(static_cast<std::size_t>(size_));
    std::iota(out.begin(), out.end(), 0);
    return out;
  }
  if (count < 1) return out;
  for (const auto& query : queries) {
    const Eigen::VectorXf point = embed(query);
    auto found = graph_->hnsw->searchKnn(point.data(), static_cast<std::size_t>(count));
    while (!found.empty()) {
      out.push_back(static_cast<int>(found.top().second));
      found.pop();
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

std::vector<int> CandidateIndex::nearest_exhaustive(const ModelSet& set, const RetrievalModel& query,
                                                   int count) const {
  const Eigen::VectorXf point = embed(query);
  std::vector<std::pair<float, int>> all;
  all.reserve(static_cast<std::size_t>(set.size()));
  for (int b = 0; b < set.size(); ++b) all.emplace_back((embed(set, b) - point).squaredNorm(), b);
  const auto keep = static_cast<std::size_t>(std::clamp(count, 0, set.size()));
  std::partial_sort(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(keep), all.end());
  std::vector<int> out;
  for (std::size_t i = 0; i < keep; ++i) out.push_back(all[i].second);
  std::sort(out.begin(), out.end());
  return out;
}

// The two files.

namespace {

constexpr char kMagic[8] = {'P', 'S', 'C', 'A', 'N', 'D', 'S', '1'};
constexpr std::uint32_t kVersion = 1;

template <class T>
void put(std::string& out, const T& value) {
  out.append(reinterpret_cast<const char*>(&value), sizeof(T));
}

// Reads from a header, failing (not throwing) when it runs out.
struct Reader {
  std::string_view bytes;
  std::size_t at = 0;
  template <class T>
  bool get(T& value) {
    if (bytes.size() - at < sizeof(T)) return false;
    std::memcpy(&value, bytes.data() + at, sizeof(T));
    at += sizeof(T);
    return true;
  }
  bool get_floats(float* out, std::size_t count) {
    if ((bytes.size() - at) / sizeof(float) < count) return false;
    std::memcpy(out, bytes.data() + at, count * sizeof(float));
    at += count * sizeof(float);
    return true;
  }
};

std::filesystem::path graph_path(const std::filesystem::path& path) {
  std::filesystem::path graph = path;
  graph += ".graph";
  return graph;
}

}  // namespace

Status CandidateIndex::write(const std::filesystem::path& path, std::string_view key) const {
  // The graph, through hnswlib's own writer, to a temporary file renamed into place.
  const std::filesystem::path graph = graph_path(path);
  std::filesystem::path scratch = graph;
  scratch += ".partial";
  try {
    graph_->hnsw->saveIndex(scratch.string());
  } catch (const std::exception& e) {
    std::filesystem::remove(scratch);
    return file_error(ErrorKind::io, graph.string(), "cannot be written: {}", e.what());
  }
  auto bytes = read_file(scratch);
  if (!bytes) {
    std::error_code ec;
    std::filesystem::remove(scratch, ec);
    return bytes.take_error();
  }
  std::error_code ec;
  std::filesystem::rename(scratch, graph, ec);
  if (ec) {
    std::filesystem::remove(scratch, ec);
    return file_error(ErrorKind::io, graph.string(), "cannot be written: {}", ec.message());
  }
  std::string header(kMagic, sizeof(kMagic));
  put(header, kVersion);
  put(header, static_cast<std::uint32_t>(key.size()));
  header.append(key);
  put(header, static_cast<std::int32_t>(size_));
  put(header, static_cast<std::int32_t>(frames_));
  put(header, static_cast<std::int32_t>(dims()));
  put(header, static_cast<std::uint64_t>(bytes->size()));
  put(header, fnv1a_words(*bytes));
  header.append(reinterpret_cast<const char*>(raw_mean_.data()), static_cast<std::size_t>(raw_mean_.size()) * sizeof(float));
  header.append(reinterpret_cast<const char*>(reduce_.data()), static_cast<std::size_t>(reduce_.size()) * sizeof(float));
  put(header, fnv1a_words(header));
  return write_file_atomic(path, header);
}

Expected<std::shared_ptr<const CandidateIndex>> CandidateIndex::open(const std::filesystem::path& path,
                                                                     std::string_view key, int size) {
  auto header = read_file(path);
  if (!header) return header.take_error();
  const auto damaged = [&](std::string_view why) {
    return file_error(ErrorKind::bad_input, path.string(), "is not a usable candidate index: {}", why);
  };
  if (header->size() < sizeof(kMagic) + sizeof(std::uint64_t) || std::memcmp(header->data(), kMagic, sizeof(kMagic)) != 0) {
    return damaged("not a candidate index");
  }
  const std::string_view body(header->data(), header->size() - sizeof(std::uint64_t));
  std::uint64_t stored_hash = 0;
  std::memcpy(&stored_hash, header->data() + body.size(), sizeof(stored_hash));
  if (fnv1a_words(body) != stored_hash) return damaged("its checksum does not match (damaged or cut short)");
  Reader in{body, sizeof(kMagic)};
  std::uint32_t version = 0, key_size = 0;
  if (!in.get(version) || version != kVersion) return damaged("another version");
  if (!in.get(key_size) || key_size > body.size() - in.at) return damaged("cut short");
  if (body.substr(in.at, key_size) != key) return damaged("built from other behaviours or settings (stale)");
  in.at += key_size;
  std::int32_t stored_size = 0, frames = 0, dims = 0;
  std::uint64_t graph_bytes = 0, graph_hash = 0;
  if (!in.get(stored_size) || !in.get(frames) || !in.get(dims) || !in.get(graph_bytes) || !in.get(graph_hash)) {
    return damaged("cut short");
  }
  if (stored_size != size) return damaged("built for another number of behaviours (stale)");
  if (frames < 1 || frames > 256 || dims < 1 || dims > frames * kFeatureDims) return damaged("bad embedding shape");
  std::shared_ptr<CandidateIndex> index(new CandidateIndex());
  index->size_ = size;
  index->frames_ = frames;
  const int raw = frames * kFeatureDims;
  index->raw_mean_.resize(raw);
  index->reduce_.resize(raw, dims);
  if (!in.get_floats(index->raw_mean_.data(), static_cast<std::size_t>(raw)) ||
      !in.get_floats(index->reduce_.data(), static_cast<std::size_t>(raw) * static_cast<std::size_t>(dims)) ||
      in.at != body.size()) {
    return damaged("cut short");
  }
  const std::filesystem::path graph = graph_path(path);
  auto graph_data = read_file(graph);
  if (!graph_data) return graph_data.take_error();
  if (graph_data->size() != graph_bytes || fnv1a_words(*graph_data) != graph_hash) {
    return file_error(ErrorKind::bad_input, graph.string(), "does not match {} (damaged or from another build)",
                      path.filename().string());
  }
  index->graph_ = std::make_unique<Graph>(dims);
  try {
    index->graph_->hnsw = std::make_unique<hnswlib::HierarchicalNSW<float>>(&index->graph_->space, graph.string());
  } catch (const std::exception& e) {
    return file_error(ErrorKind::bad_input, graph.string(), "cannot be read: {}", e.what());
  }
  if (index->graph_->hnsw->cur_element_count != static_cast<std::size_t>(size)) {
    return file_error(ErrorKind::bad_input, graph.string(), "holds another number of behaviours");
  }
  return std::shared_ptr<const CandidateIndex>(std::move(index));
}

}  // namespace ps
