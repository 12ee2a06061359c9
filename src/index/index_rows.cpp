#include "index/index_rows.hpp"

#include <bit>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstring>

#include "core/hash.hpp"
#include "features/feature_joints.hpp"

namespace ps {

namespace {

// Far above any real behaviour (an hour at 1000 Hz), far below what overflows.
constexpr std::int64_t kMaxFrames = 4'000'000;
constexpr std::int64_t kMaxGplvmPoints = 100'000;
constexpr std::int64_t kMaxLatentDims = 10;

std::span<const std::byte> bytes_of(std::string_view text) {
  return {reinterpret_cast<const std::byte*>(text.data()), text.size()};
}

template <typename T>
bool sized(std::span<const std::byte> blob, std::int64_t count) {
  return count >= 0 && blob.size() == static_cast<std::size_t>(count) * sizeof(T);
}

template <typename T>
void copy_into(std::span<const std::byte> blob, T* out) {
  if (!blob.empty()) std::memcpy(out, blob.data(), blob.size());
}

}  // namespace

Error corrupt_row(const RowRef& row, std::string_view column, std::string_view problem) {
  return file_error(ErrorKind::bad_input, std::string(row.file),
                    "corrupt index: {} row {}, column {}: {} (rebuild it with `import --rebuild`)",
                    row.table, row.id, column, problem);
}

std::int64_t RowReader::integer(int column, std::string_view name, std::int64_t low, std::int64_t high) {
  if (error) return 0;
  if (s_.column_type(column) != sql::Statement::Type::integer) {
    error = corrupt_row(row_, name, "not an integer");
    return 0;
  }
  const std::int64_t value = s_.column_int(column);
  if (value < low || value > high) {
    error = corrupt_row(row_, name, fmt::format("{} is out of range", value));
    return 0;
  }
  return value;
}

double RowReader::real(int column, std::string_view name) {
  if (error) return 0;
  const auto type = s_.column_type(column);
  const double value = s_.column_double(column);
  if ((type != sql::Statement::Type::real && type != sql::Statement::Type::integer) || !std::isfinite(value)) {
    error = corrupt_row(row_, name, "not a finite number");
    return 0;
  }
  return value;
}

std::span<const std::byte> RowReader::blob(int column, std::string_view name) {
  if (error) return {};
  const auto type = s_.column_type(column);
  if (type == sql::Statement::Type::null) return {};  // an empty blob may be stored as NULL
  if (type != sql::Statement::Type::blob) {
    error = corrupt_row(row_, name, "not a blob");
    return {};
  }
  return s_.column_blob(column);
}

std::int64_t row_checksum(std::span<const std::int64_t> shape,
                          std::span<const std::span<const std::byte>> blobs) {
  std::uint64_t hash = kFnvOffset;
  auto add = [&](std::uint64_t value) {
    char bytes[8];
    for (int i = 0; i < 8; ++i) bytes[i] = static_cast<char>((value >> (8 * i)) & 0xFF);
    hash = fnv1a(std::string_view(bytes, 8), hash);
  };
  for (const std::int64_t value : shape) add(static_cast<std::uint64_t>(value));
  for (const auto blob : blobs) {
    add(blob.size());
    hash = fnv1a(std::string_view(reinterpret_cast<const char*>(blob.data()), blob.size()), hash);
  }
  return std::bit_cast<std::int64_t>(hash);
}

Expected<double> parse_feature_fps(std::string_view text, std::string_view file) {
  double fps = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), fps);
  if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(fps) || fps <= 0 ||
      fps > 1000) {
    return file_error(ErrorKind::bad_input, std::string(file),
                      "corrupt index: meta feature_fps is '{}', not a frame rate in (0, 1000] "
                      "(rebuild it with `import --rebuild`)",
                      text.substr(0, 40));
  }
  return fps;
}

std::int64_t features_checksum(std::int64_t frames, std::int64_t dims, std::span<const std::byte> data) {
  const std::int64_t shape[] = {frames, dims};
  const std::span<const std::byte> blobs[] = {data};
  return row_checksum(shape, blobs);
}

std::int64_t pca_checksum(std::int64_t dims, std::int64_t components, std::span<const std::byte> mean,
                          std::span<const std::byte> basis, std::span<const std::byte> variances) {
  const std::int64_t shape[] = {dims, components};
  const std::span<const std::byte> blobs[] = {mean, basis, variances};
  return row_checksum(shape, blobs);
}

std::int64_t jvh_checksum(std::span<const std::byte> histogram) {
  const std::span<const std::byte> blobs[] = {histogram};
  return row_checksum({}, blobs);
}

std::int64_t gplvm_checksum(std::string_view settings, std::int64_t points, std::int64_t latent_dims,
                            std::span<const std::byte> frames, std::span<const std::byte> latent,
                            std::span<const std::byte> kernel, double log_likelihood) {
  const std::int64_t shape[] = {points, latent_dims, std::bit_cast<std::int64_t>(log_likelihood)};
  const std::span<const std::byte> blobs[] = {bytes_of(settings), frames, latent, kernel};
  return row_checksum(shape, blobs);
}

Expected<BehaviorData> decode_behavior(const BehaviorRow& r, std::string_view file) {
  const RowRef behaviors{file, "behaviors", r.id};
  const RowRef features{file, "behavior_features", r.id};
  const RowRef pca{file, "behavior_pca", r.id};
  const RowRef jvh{file, "behavior_jvh", r.id};
  if (r.start_frame < 0 || r.start_frame >= INT_MAX) return corrupt_row(behaviors, "start_frame", "out of range");
  if (r.end_frame <= r.start_frame || r.end_frame > INT_MAX) {
    return corrupt_row(behaviors, "end_frame", "not after start_frame");
  }
  // Shapes and sizes first: nothing is allocated from a declared shape the blob does not match.
  if (r.dims != kFeatureDims) return corrupt_row(features, "dims", fmt::format("{}, not {}", r.dims, kFeatureDims));
  if (r.frames < 1 || r.frames > kMaxFrames) return corrupt_row(features, "frames", "out of range");
  if (!sized<float>(r.features, r.frames * r.dims)) {
    return corrupt_row(features, "data", fmt::format("{} bytes for {} x {} floats", r.features.size(), r.frames, r.dims));
  }
  if (r.features_checksum != features_checksum(r.frames, r.dims, r.features)) {
    return corrupt_row(features, "checksum", "the feature data do not match their checksum");
  }
  if (r.pca_dims != r.dims) return corrupt_row(pca, "dims", "differs from the features'");
  if (r.components < 0 || r.components > r.dims) return corrupt_row(pca, "components", "out of range");
  if (!sized<float>(r.mean, r.dims)) return corrupt_row(pca, "mean", "wrong size");
  if (!sized<float>(r.basis, r.dims * r.components)) return corrupt_row(pca, "basis", "wrong size");
  if (!sized<float>(r.variances, r.components)) return corrupt_row(pca, "variances", "wrong size");
  if (r.pca_checksum != pca_checksum(r.pca_dims, r.components, r.mean, r.basis, r.variances)) {
    return corrupt_row(pca, "checksum", "the PCA model does not match its checksum");
  }
  if (!sized<float>(r.histogram, r.dims)) return corrupt_row(jvh, "histogram", "wrong size");
  if (r.jvh_checksum != jvh_checksum(r.histogram)) {
    return corrupt_row(jvh, "checksum", "the histogram does not match its checksum");
  }

  BehaviorData data;
  data.start_frame = static_cast<int>(r.start_frame);
  data.end_frame = static_cast<int>(r.end_frame);
  data.features.resize(r.frames, r.dims);
  copy_into(r.features, data.features.data());
  data.pca.mean.resize(r.dims);
  copy_into(r.mean, data.pca.mean.data());
  data.pca.basis.resize(r.dims, r.components);
  copy_into(r.basis, data.pca.basis.data());
  data.pca.variances.resize(r.components);
  copy_into(r.variances, data.pca.variances.data());
  data.velocity_histogram.resize(r.dims);
  copy_into(r.histogram, data.velocity_histogram.data());
  // A checksum says the bytes are as written; finite values say they were sane then.
  if (!data.features.allFinite()) return corrupt_row(features, "data", "not finite");
  if (!data.pca.mean.allFinite() || !data.pca.basis.allFinite() || !data.pca.variances.allFinite()) {
    return corrupt_row(pca, "mean", "not finite");
  }
  if (!data.velocity_histogram.allFinite()) return corrupt_row(jvh, "histogram", "not finite");
  return data;
}

Expected<GplvmParams> decode_gplvm(const GplvmRow& r, std::string_view file) {
  const RowRef row{file, "behavior_gplvm", r.id};
  if (r.points < 2 || r.points > kMaxGplvmPoints) return corrupt_row(row, "points", "out of range");
  if (r.latent_dims < 1 || r.latent_dims > kMaxLatentDims) return corrupt_row(row, "latent_dims", "out of range");
  if (!sized<std::int32_t>(r.frames, r.points)) return corrupt_row(row, "frames", "wrong size");
  if (!sized<double>(r.latent, r.points * r.latent_dims)) return corrupt_row(row, "latent", "wrong size");
  if (!sized<double>(r.kernel, 4)) return corrupt_row(row, "kernel", "wrong size");
  if (r.checksum != gplvm_checksum(r.settings, r.points, r.latent_dims, r.frames, r.latent, r.kernel,
                                   r.log_likelihood)) {
    return corrupt_row(row, "checksum", "the model does not match its checksum");
  }
  std::vector<std::int32_t> frames(static_cast<std::size_t>(r.points));
  copy_into(r.frames, frames.data());
  double kernel[4];
  copy_into(r.kernel, kernel);
  GplvmParams params;
  params.latent.resize(r.points, r.latent_dims);
  copy_into(r.latent, params.latent.data());
  params.frames.assign(frames.begin(), frames.end());
  params.rbf_variance = kernel[0];
  params.inverse_width = kernel[1];
  params.bias_variance = kernel[2];
  params.noise_variance = kernel[3];
  params.log_likelihood = r.log_likelihood;
  // Frame indices against the behaviour and the kernel's values are checked by
  // build_gplvm_model, which has the features.
  return params;
}

}  // namespace ps
