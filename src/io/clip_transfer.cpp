#include "io/clip_transfer.hpp"

#include <cstdint>
#include <cstring>

namespace ps {

namespace {

// Values are copied as their bytes: ints, doubles and Eigen's fixed-size vectors and
// quaternions (plain storage, though not formally trivially copyable).
class Writer {
 public:
  template <typename T>
  void put(const T& value) {
    out_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  void put_string(const std::string& text) {
    put<std::uint64_t>(text.size());
    out_ += text;
  }
  template <typename T>
  void put_vector(const std::vector<T>& values) {
    put<std::uint64_t>(values.size());
    out_.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
  }
  std::string take() { return std::move(out_); }

 private:
  std::string out_;
};

class Reader {
 public:
  explicit Reader(std::string_view bytes) : bytes_(bytes) {}
  bool ok() const { return ok_; }
  template <typename T>
  T get() {
    T value{};
    if (!need(sizeof(T))) return value;
    std::memcpy(static_cast<void*>(&value), bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return value;
  }
  std::string get_string() {
    const auto size = get<std::uint64_t>();
    if (!need(size)) return {};
    std::string text(bytes_.substr(at_, size));
    at_ += size;
    return text;
  }
  template <typename T>
  std::vector<T> get_vector() {
    const auto size = get<std::uint64_t>();
    if (size > bytes_.size() / sizeof(T) || !need(size * sizeof(T))) return ok_ = false, std::vector<T>{};
    std::vector<T> values(size);
    std::memcpy(static_cast<void*>(values.data()), bytes_.data() + at_, size * sizeof(T));
    at_ += size * sizeof(T);
    return values;
  }

 private:
  bool need(std::uint64_t size) {
    if (!ok_ || size > bytes_.size() - at_) return ok_ = false;
    return true;
  }
  std::string_view bytes_;
  std::size_t at_ = 0;
  bool ok_ = true;
};

}  // namespace

std::string encode_clips(const Expected<std::vector<Clip>>& clips) {
  Writer w;
  w.put<std::uint8_t>(clips ? 1 : 0);
  if (!clips) {
    const Error& e = clips.error();
    w.put<std::int32_t>(static_cast<std::int32_t>(e.kind));
    w.put_string(e.message);
    w.put_string(e.file);
    w.put<std::int32_t>(e.line);
    w.put<std::int32_t>(e.column);
    return w.take();
  }
  w.put<std::uint64_t>(clips->size());
  for (const Clip& clip : *clips) {
    const Skeleton& s = *clip.skeleton;
    w.put_string(s.name());
    w.put<std::int32_t>(s.size());
    for (int j = 0; j < s.size(); ++j) {
      w.put_string(s.joint_name(j));
      w.put<std::int32_t>(s.parent(j));
      w.put<Vec3>(s.offset_m(j));
      w.put<std::uint8_t>(s.is_end_site(j) ? 1 : 0);
    }
    w.put<double>(clip.fps);
    w.put<std::int32_t>(clip.frames);
    w.put_vector(clip.translated_joints);
    w.put_vector(clip.rotations);
    w.put_vector(clip.translations);
    w.put_string(clip.source);
    w.put_string(clip.format);
    w.put_string(clip.take_name);
  }
  return w.take();
}

Expected<std::vector<Clip>> decode_clips(std::string_view bytes, const std::string& file) {
  Reader r(bytes);
  auto cut = [&] { return file_error(ErrorKind::internal, file, "the reader's answer is cut or malformed"); };
  const auto ok = r.get<std::uint8_t>();
  if (!r.ok()) return cut();
  if (ok == 0) {
    Error e;
    e.kind = static_cast<ErrorKind>(r.get<std::int32_t>());
    e.message = r.get_string();
    e.file = r.get_string();
    e.line = r.get<std::int32_t>();
    e.column = r.get<std::int32_t>();
    if (!r.ok()) return cut();
    return e;
  }
  const auto count = r.get<std::uint64_t>();
  std::vector<Clip> clips;
  for (std::uint64_t c = 0; c < count && r.ok(); ++c) {
    RawSkeleton raw;
    raw.name = r.get_string();
    const auto joints = r.get<std::int32_t>();
    for (std::int32_t j = 0; j < joints && r.ok(); ++j) {
      std::string name = r.get_string();
      const auto parent = r.get<std::int32_t>();
      const auto offset = r.get<Vec3>();
      const bool end_site = r.get<std::uint8_t>() != 0;
      raw.add(std::move(name), parent, offset, end_site);
    }
    Clip clip;
    clip.fps = r.get<double>();
    clip.frames = r.get<std::int32_t>();
    clip.translated_joints = r.get_vector<int>();
    clip.rotations = r.get_vector<Quat>();
    clip.translations = r.get_vector<Vec3>();
    clip.source = r.get_string();
    clip.format = r.get_string();
    clip.take_name = r.get_string();
    if (!r.ok()) return cut();
    // Built from joints already in depth-first order, the skeleton keeps their indices.
    auto skeleton = Skeleton::build(raw);
    if (!skeleton) return skeleton.take_error();
    clip.skeleton = std::make_shared<const Skeleton>(std::move(*skeleton));
    if (auto status = clip.validate(); !status) return status.take_error();
    clips.push_back(std::move(clip));
  }
  if (!r.ok()) return cut();
  return clips;
}

}  // namespace ps
