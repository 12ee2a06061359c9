// libFuzzer target: arbitrary bytes as the index's row values (meta feature_fps, a
// behaviour's shapes and blobs, a GP-LVM model) through the decoding the reader uses
// (src/index/index_rows.hpp) after it has read the columns. Contract: bad input is an
// ErrorKind::bad_input error naming the file; what decodes has the declared shapes
// and finite values. Anything else aborts; the sanitizers catch the crashes.
//
// Input: byte 0 picks the row (0 fps, 1 behaviour, 2 GP-LVM); byte 1's low bit says
// to store the true checksums (so the fuzzer reaches the value checks); then the
// shape fields, then 16-bit blob lengths, then the blobs' bytes back to back.
#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>
#include <string_view>

#include "features/feature_joints.hpp"
#include "index/index_rows.hpp"

namespace {

constexpr std::string_view kFile = "fuzz.db";

class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  std::uint64_t number(int width) {
    std::uint64_t value = 0;
    for (int i = 0; i < width; ++i) value |= static_cast<std::uint64_t>(byte()) << (8 * i);
    return value;
  }
  std::span<const std::byte> take(std::size_t count) {
    count = std::min(count, size_ - at_);
    const auto* start = reinterpret_cast<const std::byte*>(data_ + at_);
    at_ += count;
    return {start, count};
  }
  std::string_view rest() {
    const auto span = take(size_ - at_);
    return {reinterpret_cast<const char*>(span.data()), span.size()};
  }

 private:
  std::uint8_t byte() { return at_ < size_ ? data_[at_++] : 0; }
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t at_ = 0;
};

void check_error(const ps::Error& error) {
  if (error.kind != ps::ErrorKind::bad_input || error.file != kFile || error.message.empty()) std::abort();
}

void behaviour(Bytes& in, bool true_sums) {
  ps::BehaviorRow row;
  row.id = static_cast<std::int64_t>(in.number(1));
  row.start_frame = static_cast<std::int32_t>(in.number(4));
  row.end_frame = static_cast<std::int32_t>(in.number(4));
  row.frames = static_cast<std::int16_t>(in.number(2));
  row.dims = static_cast<std::int8_t>(in.number(1));
  row.pca_dims = static_cast<std::int8_t>(in.number(1));
  row.components = static_cast<std::int8_t>(in.number(1));
  std::size_t lengths[5];
  for (auto& length : lengths) length = in.number(2);
  row.features = in.take(lengths[0]);
  row.mean = in.take(lengths[1]);
  row.basis = in.take(lengths[2]);
  row.variances = in.take(lengths[3]);
  row.histogram = in.take(lengths[4]);
  if (true_sums) {
    row.features_checksum = ps::features_checksum(row.frames, row.dims, row.features);
    row.pca_checksum = ps::pca_checksum(row.pca_dims, row.components, row.mean, row.basis, row.variances);
    row.jvh_checksum = ps::jvh_checksum(row.histogram);
  } else {
    row.features_checksum = static_cast<std::int64_t>(in.number(8));
    row.pca_checksum = static_cast<std::int64_t>(in.number(8));
    row.jvh_checksum = static_cast<std::int64_t>(in.number(8));
  }
  const auto data = ps::decode_behavior(row, kFile);
  if (!data) return check_error(data.error());
  if (data->features.rows() != row.frames || data->features.cols() != ps::kFeatureDims ||
      data->pca.dims() != ps::kFeatureDims || data->pca.components() != row.components ||
      data->pca.variances.size() != row.components || data->velocity_histogram.size() != ps::kFeatureDims ||
      !data->features.allFinite() || data->end_frame <= data->start_frame) {
    std::abort();
  }
}

void gplvm(Bytes& in, bool true_sums) {
  ps::GplvmRow row;
  row.id = static_cast<std::int64_t>(in.number(1));
  row.points = static_cast<std::int32_t>(in.number(4));
  row.latent_dims = static_cast<std::int8_t>(in.number(1));
  double likelihood = 0;
  const auto bits = in.number(8);
  std::memcpy(&likelihood, &bits, sizeof likelihood);
  row.log_likelihood = likelihood;
  std::size_t lengths[4];
  for (auto& length : lengths) length = in.number(2);
  const auto settings = in.take(lengths[0]);
  row.settings = {reinterpret_cast<const char*>(settings.data()), settings.size()};
  row.frames = in.take(lengths[1]);
  row.latent = in.take(lengths[2]);
  row.kernel = in.take(lengths[3]);
  row.checksum = true_sums ? ps::gplvm_checksum(row.settings, row.points, row.latent_dims, row.frames,
                                                row.latent, row.kernel, row.log_likelihood)
                           : static_cast<std::int64_t>(in.number(8));
  const auto params = ps::decode_gplvm(row, kFile);
  if (!params) return check_error(params.error());
  if (static_cast<std::int64_t>(params->frames.size()) != row.points || params->latent.rows() != row.points ||
      params->latent_dims() != row.latent_dims) {
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes in(data, size);
  const auto kind = in.number(1) % 3;
  const bool true_sums = (in.number(1) & 1) != 0;
  if (kind == 0) {
    const auto fps = ps::parse_feature_fps(in.rest(), kFile);
    if (!fps) {
      check_error(fps.error());
    } else if (!(*fps > 0 && *fps <= 1000)) {
      std::abort();
    }
  } else if (kind == 1) {
    behaviour(in, true_sums);
  } else {
    gplvm(in, true_sums);
  }
  return 0;
}
