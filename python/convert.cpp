#include "convert.hpp"

#include <cmath>
#include <optional>

#include "core/json_text.hpp"
#include "features/body_features.hpp"
#include "skeleton/kinematics.hpp"
#include "errors.hpp"

namespace ps::python {

py::object to_python(const nlohmann::json& value) {
  // Never released: a static py::object would be destroyed after the interpreter.
  static const py::handle loads = py::object(py::module_::import("json").attr("loads")).release();
  return loads(value.dump());
}

py::dict take_dict(const Take& take) {
  const auto n = static_cast<py::ssize_t>(take.samples());
  py::array_t<double> times(n), quaternions({n, py::ssize_t{4}}), angles({n, py::ssize_t{kPuppetAngleCount}});
  auto t = times.mutable_unchecked<1>();
  auto q = quaternions.mutable_unchecked<2>();
  auto a = angles.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < n; ++i) {
    const PuppetPose& pose = take.poses[static_cast<std::size_t>(i)];
    t(i) = take.times_s[static_cast<std::size_t>(i)];
    q(i, 0) = pose.torso.w();
    q(i, 1) = pose.torso.x();
    q(i, 2) = pose.torso.y();
    q(i, 3) = pose.torso.z();
    for (int k = 0; k < kPuppetAngleCount; ++k) a(i, k) = puppet_angle(pose, k);
  }
  py::dict out;
  out["times"] = times;
  out["quaternions"] = quaternions;
  out["angles"] = angles;
  return out;
}

Take take_from_arrays(const DoubleArray& times, const DoubleArray& quaternions, const DoubleArray& angles,
                      const std::string& source) {
  const py::ssize_t n = times.ndim() == 1 ? times.shape(0) : -1;
  auto shape_error = [&](const char* what, const char* shape) {
    raise(file_error(ErrorKind::usage, source, "{} must have shape {} for {} times", what, shape, n));
  };
  if (n < 0) raise(file_error(ErrorKind::usage, source, "times must be one-dimensional"));
  if (quaternions.ndim() != 2 || quaternions.shape(0) != n || quaternions.shape(1) != 4) {
    shape_error("quaternions", "(n, 4)");
  }
  if (angles.ndim() != 2 || angles.shape(0) != n || angles.shape(1) != kPuppetAngleCount) {
    shape_error("angles", "(n, 14)");
  }
  auto t = times.unchecked<1>();
  auto q = quaternions.unchecked<2>();
  auto a = angles.unchecked<2>();
  Take take;
  take.source = source;
  for (py::ssize_t i = 0; i < n; ++i) {
    PuppetPose pose;
    // Normalised as the take reader does; a zero quaternion stays zero and is refused.
    Quat torso(q(i, 0), q(i, 1), q(i, 2), q(i, 3));
    const double norm = torso.norm();
    if (norm > 0 && std::isfinite(norm)) torso.coeffs() /= norm;
    pose.torso = torso;
    for (int k = 0; k < kPuppetAngleCount; ++k) puppet_angle(pose, k) = a(i, k);
    take.times_s.push_back(t(i));
    take.poses.push_back(pose);
  }
  if (auto valid = validate_take(take); !valid) raise(with_context(valid.take_error(), "", source));
  return take;
}

namespace {

// The axis a clip's features take as up, as "y", "-z", ...; nullopt off-axis or for
// a rig whose feature joints cannot be found.
std::optional<std::string> up_axis(const Clip& clip, const JointMapping* mapping) {
  auto extractor = FeatureExtractor::create(clip.skeleton, mapping);
  if (!extractor) return std::nullopt;
  const Vec3 up = extractor->clip_up(clip);
  for (int axis = 0; axis < 3; ++axis) {
    if (std::abs(std::abs(up[axis]) - 1.0) < 1e-9) {
      return std::string(up[axis] < 0 ? "-" : "") + "xyz"[axis];
    }
  }
  return std::nullopt;
}

}  // namespace

py::dict motion_dict(const Clip& clip, const JointMapping* mapping) {
  const Skeleton& s = *clip.skeleton;
  const auto frames = static_cast<py::ssize_t>(clip.frames);
  const auto joints = static_cast<py::ssize_t>(s.size());
  py::array_t<float> positions({frames, joints, py::ssize_t{3}});
  std::optional<std::string> up;
  float* xyz = positions.mutable_data();  // the array is ours alone until returned
  {
    py::gil_scoped_release release;
    const ClipPoses poses = forward_kinematics(clip);
    for (std::size_t i = 0; i < poses.positions_m.size(); ++i) {
      for (int c = 0; c < 3; ++c) xyz[3 * i + static_cast<std::size_t>(c)] = static_cast<float>(poses.positions_m[i][c]);
    }
    up = up_axis(clip, mapping);
  }
  py::array_t<float> rest({joints, py::ssize_t{3}});
  const auto rest_m = s.rest_positions_m();
  for (py::ssize_t j = 0; j < joints; ++j) {
    for (int c = 0; c < 3; ++c) rest.mutable_at(j, c) = static_cast<float>(rest_m[static_cast<std::size_t>(j)][c]);
  }
  py::list names, parents, end_sites;
  for (int j = 0; j < s.size(); ++j) {
    names.append(s.joint_name(j));
    parents.append(s.parent(j));
    end_sites.append(s.is_end_site(j));
  }
  py::dict out;
  out["joint_names"] = names;
  out["parents"] = parents;
  out["end_sites"] = end_sites;
  out["fps"] = clip.fps;
  out["positions"] = positions;
  out["rest"] = rest;
  out["format"] = clip.format;
  out["source"] = clip.source;
  out["up"] = up ? py::object(py::str(*up)) : py::object(py::none());
  auto found = map_feature_joints(s, mapping);
  out["feature_joints"] = found ? py::object(feature_joints_dict(*found)) : py::object(py::none());
  return out;
}

py::dict feature_joints_dict(const FeatureJointMap& map, const std::vector<int>& input_of_joint) {
  auto input = [&](int joint) -> py::object {
    if (input_of_joint.empty()) return py::int_(joint);
    const int j = input_of_joint[static_cast<std::size_t>(joint)];
    return j < 0 ? py::object(py::none()) : py::object(py::int_(j));
  };
  py::dict out;
  out["root"] = input(map.root);
  for (int k = 0; k < kFeatureJointCount; ++k) {
    out[py::str(std::string(feature_joint_name(k)))] = input(map.joints[static_cast<std::size_t>(k)]);
  }
  return out;
}

QuerySettings query_settings(const py::kwargs& kwargs) {
  QuerySettings s;
  for (const auto& [key, value] : kwargs) {
    const std::string name = py::str(key);
    if (value.is_none()) continue;  // the default
    if (name == "method") {
      s.method = value.cast<std::string>();
    } else if (name == "top") {
      s.top = value.cast<int>();
    } else if (name == "threads") {
      s.threads = value.cast<int>();
    } else if (name == "jvh") {
      s.jvh = value.cast<bool>();
    } else if (name == "limbs") {
      std::string text;
      if (py::isinstance<py::str>(value)) {
        text = value.cast<std::string>();
      } else {
        for (const auto& limb : value) text += (text.empty() ? "" : ",") + limb.cast<std::string>();
      }
      s.limbs = unwrap(LimbChoice::parse(text));
    } else if (name == "exact") {
      s.retrieval.exact = value.cast<bool>();
    } else if (name == "samples") {
      s.retrieval.samples = value.cast<int>();
    } else if (name == "dims") {
      s.retrieval.subspace_dims = value.cast<int>();
    } else if (name == "seed") {
      s.retrieval.seed = value.cast<std::uint64_t>();
    } else if (name == "one_skeleton") {
      s.one_skeleton = value.cast<bool>();
    } else if (name == "candidates") {
      s.candidates = value.cast<int>();
    } else {
      throw py::type_error("unexpected keyword argument '" + name +
                           "' (query settings: method, top, threads, jvh, limbs, exact, samples, dims, "
                           "seed, one_skeleton, candidates)");
    }
  }
  check(s.validate());
  return s;
}

bool joint_mapping(const py::object& value, JointMapping& out) {
  if (value.is_none()) return false;
  if (py::isinstance<py::dict>(value)) {
    nlohmann::json object = nlohmann::json::object();
    for (const auto& [key, joint] : value.cast<py::dict>()) object[py::str(key).cast<std::string>()] = py::str(joint).cast<std::string>();
    // Through the mapping file's parser, so a dict is checked as a --map file is.
    out = unwrap(parse_joint_mapping(object.dump(), "mapping"));
    return true;
  }
  const std::string path = py::str(value);
  Expected<JointMapping> read = make_error(ErrorKind::internal, "unread");
  {
    py::gil_scoped_release release;
    read = read_joint_mapping(path);
  }
  out = unwrap(std::move(read));
  return true;
}

}  // namespace ps::python
