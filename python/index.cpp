// puppetsearch.Index: one index opened read-only and loaded once (load_index), then
// any number of queries, behaviour listings, previews and exports against it.
#include "index.hpp"

#include <cctype>
#include <climits>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>

#include "app/export.hpp"
#include "app/positions_query.hpp"
#include "app/query.hpp"
#include "app/query_json.hpp"
#include "app/stored_skeleton.hpp"
#include "convert.hpp"
#include "errors.hpp"
#include "io/motion_writer.hpp"

namespace ps::python {

namespace {

// Releases the GIL while `work` runs (it must not touch Python objects), then
// raises its error, if any, with the GIL held again.
template <typename Work>
auto without_gil(Work&& work) {
  std::optional<decltype(work())> result;
  {
    py::gil_scoped_release release;
    result.emplace(work());
  }
  return unwrap(std::move(*result));
}

bool same_models(const RetrievalSettings& a, const RetrievalSettings& b) {
  // What ModelSet::build takes from the settings.
  return a.subspace_dims == b.subspace_dims && a.samples == b.samples && a.seed == b.seed;
}

Vec3 up_vector(const std::string& up) {
  const bool negative = !up.empty() && up[0] == '-';
  const std::string axis = negative ? up.substr(1) : up;
  Vec3 v = Vec3::Zero();
  if (axis == "x" || axis == "X") v.x() = 1;
  else if (axis == "y" || axis == "Y") v.y() = 1;
  else if (axis == "z" || axis == "Z") v.z() = 1;
  else raise(make_error(ErrorKind::usage, "up must be \"x\", \"y\" or \"z\" (or \"-x\", ...), got '{}'", up));
  return negative ? Vec3(-v) : v;
}

}  // namespace

class PyIndex {
 public:
  explicit PyIndex(const std::string& path) : path_(path) {
    RetrievalSettings defaults;
    without_gil([&]() -> Status {
      auto index = Index::open(path_, false);
      if (!index) return index.take_error();
      index_.emplace(std::move(*index));
      return load(defaults);
    });
  }

  py::object behaviors() {
    auto list = without_gil([&]() -> Expected<std::vector<BehaviorEntry>> {
      std::lock_guard lock(mutex_);
      if (!index_) return closed();
      return index_->behaviors();
    });
    nlohmann::json out = nlohmann::json::array();
    for (const auto& b : list) out.push_back(behavior_json(b));
    return to_python(out);
  }

  py::object query_take(const std::string& path, const py::kwargs& kwargs) {
    const QuerySettings settings = query_settings(kwargs);
    return to_python(without_gil([&]() -> Expected<nlohmann::json> {
      auto loaded = loaded_for(settings);
      if (!loaded) return loaded.take_error();
      // No query skeleton is the first problem, before the file's own (as the CLI).
      if (auto skeleton = (*loaded)->take_skeleton(); !skeleton) return skeleton.take_error();
      auto take = read_take(path);
      if (!take) return take.take_error();
      return take_answer(**loaded, *take, settings);
    }));
  }

  py::object query_take_arrays(const DoubleArray& times, const DoubleArray& quaternions, const DoubleArray& angles,
                               const std::string& source, const py::kwargs& kwargs) {
    const QuerySettings settings = query_settings(kwargs);
    const Take take = take_from_arrays(times, quaternions, angles, source);
    return to_python(without_gil([&]() -> Expected<nlohmann::json> {
      auto loaded = loaded_for(settings);
      if (!loaded) return loaded.take_error();
      return take_answer(**loaded, take, settings);
    }));
  }

  py::object query_example(const std::string& path, const py::object& start, const py::object& end,
                           const py::object& asf, const py::object& bvh_unit, const py::object& animation,
                           const py::object& mapping, const py::kwargs& kwargs) {
    const QuerySettings settings = query_settings(kwargs);
    std::optional<std::pair<int, int>> range;
    if (!start.is_none() || !end.is_none()) {
      range = std::pair{start.is_none() ? 0 : start.cast<int>(), end.is_none() ? INT_MAX : end.cast<int>()};
    }
    ReadOptions read;
    if (!asf.is_none()) read.asf_path = py::str(asf).cast<std::string>();
    if (!bvh_unit.is_none()) read.bvh_unit_m = bvh_unit.cast<double>();
    if (!animation.is_none()) read.animation = py::str(animation).cast<std::string>();
    JointMapping map;
    const bool mapped = joint_mapping(mapping, map);
    return to_python(without_gil([&]() -> Expected<nlohmann::json> {
      auto loaded = loaded_for(settings);
      if (!loaded) return loaded.take_error();
      auto features = example_features(**loaded, path, range, read, mapped ? &map : nullptr);
      if (!features) return features.take_error();
      return features_answer(**loaded, *features, settings);
    }));
  }

  py::object query_positions(const DoubleArray& positions, const std::vector<std::string>& names,
                             const std::vector<int>& parents, double fps, const std::string& up,
                             const py::object& end_sites, const py::object& mapping, const py::object& rest,
                             const std::string& source, const py::kwargs& kwargs) {
    const QuerySettings settings = query_settings(kwargs);
    JointPositions rig;
    rig.names = names;
    rig.parents = parents;
    rig.fps = fps;
    rig.source = source;
    if (!end_sites.is_none()) {
      for (const auto& flag : end_sites) rig.end_sites.push_back(flag.cast<bool>() ? 1 : 0);
    }
    if (positions.ndim() != 3 || positions.shape(1) != static_cast<py::ssize_t>(names.size()) ||
        positions.shape(2) != 3) {
      raise(file_error(ErrorKind::usage, source, "positions must have shape (frames, {}, 3) for {} joint names",
                       names.size(), names.size()));
    }
    if (!rest.is_none()) {
      const auto pose = py::cast<DoubleArray>(rest);
      if (pose.ndim() != 2 || pose.shape(0) != static_cast<py::ssize_t>(names.size()) || pose.shape(1) != 3) {
        raise(file_error(ErrorKind::usage, source, "rest must have shape ({}, 3) for {} joint names", names.size(),
                         names.size()));
      }
      for (py::ssize_t j = 0; j < pose.shape(0); ++j) rig.rest_m.emplace_back(pose.at(j, 0), pose.at(j, 1), pose.at(j, 2));
    }
    rig.frames = static_cast<int>(positions.shape(0));
    const double* data = positions.data();
    rig.positions_m.resize(static_cast<std::size_t>(positions.size() / 3));
    for (std::size_t i = 0; i < rig.positions_m.size(); ++i) {
      rig.positions_m[i] = Vec3(data[3 * i], data[3 * i + 1], data[3 * i + 2]);
    }
    const Vec3 up_axis = up_vector(up);
    JointMapping map;
    const bool mapped = joint_mapping(mapping, map);
    return to_python(without_gil([&]() -> Expected<nlohmann::json> {
      auto loaded = loaded_for(settings);
      if (!loaded) return loaded.take_error();
      auto features = positions_query_features(**loaded, rig, up_axis, mapped ? &map : nullptr);
      if (!features) return features.take_error();
      return features_answer(**loaded, *features, settings);
    }));
  }

  std::string export_behavior(std::int64_t id, const std::string& out, const py::object& format, bool overwrite) {
    std::filesystem::path target(out);
    std::optional<MotionFormat> chosen;
    if (!format.is_none()) {
      const std::string name = py::str(format);
      chosen = parse_motion_format(name);
      if (!chosen) raise(make_error(ErrorKind::usage, "format must be bvh, fbx, gltf or glb, got '{}'", name));
    }
    return without_gil([&]() -> Expected<std::string> {
      std::error_code ec;
      const bool into_dir = std::filesystem::is_directory(target, ec);
      MotionFormat f = chosen.value_or(MotionFormat::bvh);
      if (!chosen && !into_dir) {
        std::string ext = target.extension().string();
        if (!ext.empty()) ext.erase(0, 1);
        for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        const auto by_extension = parse_motion_format(ext);
        if (!by_extension) {
          return make_error(ErrorKind::usage, "{}: give format= or a file name ending in .bvh, .fbx, .gltf or .glb",
                            target.string());
        }
        f = *by_extension;
      }
      std::lock_guard lock(mutex_);
      if (!index_) return closed();
      auto exported = export_behaviors(*index_, {id}, {}, f);
      if (!exported) return exported.take_error();
      std::filesystem::path dir = target;
      if (!into_dir) {
        exported->front().file_name = target.filename().string();
        dir = target.parent_path().empty() ? std::filesystem::path(".") : target.parent_path();
      }
      auto written = write_exported(*exported, dir, overwrite, f);
      if (!written) return written.take_error();
      return written->front().string();
    });
  }

  py::dict preview(std::int64_t id) {
    // The behaviour's frames and its skeleton's stored joint mapping (import --map),
    // so its feature joints are those the index used.
    JointMapping mapping;
    auto exported = without_gil([&]() -> Expected<std::vector<ExportedBehavior>> {
      std::lock_guard lock(mutex_);
      if (!index_) return closed();
      auto cut = export_behaviors(*index_, {id});
      if (!cut) return cut.take_error();
      auto skeletons = index_->skeletons();
      if (!skeletons) return skeletons.take_error();
      for (const SkeletonEntry& entry : *skeletons) {
        if (entry.id != cut->front().behavior.skeleton_id) continue;
        auto stored = skeleton_from_json(entry.definition);
        if (!stored) return stored.take_error();
        mapping = stored->mapping;
      }
      return cut;
    });
    py::dict out = motion_dict(exported.front().clip, mapping.empty() ? nullptr : &mapping);
    out["behavior"] = to_python(behavior_json(exported.front().behavior));
    return out;
  }

  double feature_fps() {
    std::lock_guard lock(mutex_);
    if (!loaded_) raise(closed());
    return loaded_->feature_fps;
  }
  const std::string& path() const { return path_; }
  void close() {
    std::lock_guard lock(mutex_);
    loaded_.reset();
    index_.reset();
  }

 private:
  Error closed() const { return file_error(ErrorKind::usage, path_, "the index is closed"); }

  // With the mutex held.
  Status load(const RetrievalSettings& settings) {
    auto loaded = load_index(*index_, settings);
    if (!loaded) return loaded.take_error();
    loaded_ = std::make_shared<const LoadedIndex>(std::move(*loaded));
    loaded_settings_ = settings;
    return ok();
  }

  // The loaded index for these settings: reloaded when they change what the models
  // hold (subspace dimensions, DSPM's samples and seed), as each CLI query loads.
  Expected<std::shared_ptr<const LoadedIndex>> loaded_for(const QuerySettings& settings) {
    std::lock_guard lock(mutex_);
    if (!index_) return closed();
    if (!same_models(settings.retrieval, loaded_settings_)) {
      if (auto reloaded = load(settings.retrieval); !reloaded) return reloaded.take_error();
    }
    return loaded_;
  }

  // The ranking as `query --json` prints it: each hit with its match quality, from the
  // query's features (a take's on the query skeleton).
  static Expected<nlohmann::json> take_answer(const LoadedIndex& loaded, const Take& take,
                                              const QuerySettings& settings) {
    FeatureMatrix performance;
    auto found = run_take_query(loaded, take, settings, &performance);
    if (!found) return found.take_error();
    return explained_hits_json(loaded, performance.rows() > 0 ? &performance : nullptr, *found, settings.threads);
  }
  static Expected<nlohmann::json> features_answer(const LoadedIndex& loaded, const FeatureMatrix& features,
                                                  const QuerySettings& settings) {
    auto found = run_query(loaded, features, settings);
    if (!found) return found.take_error();
    return explained_hits_json(loaded, &features, *found, settings.threads);
  }

  std::string path_;
  std::mutex mutex_;  // guards index_ (one SQLite connection) and loaded_
  std::optional<Index> index_;
  std::shared_ptr<const LoadedIndex> loaded_;
  RetrievalSettings loaded_settings_;
};

void register_index(py::module_& m) {
  using namespace pybind11::literals;
  py::class_<PyIndex>(m, "Index", "An index opened read-only and loaded once; queries share it.")
      .def(py::init<const std::string&>(), "path"_a)
      .def_property_readonly("path", &PyIndex::path)
      .def_property_readonly("feature_fps", &PyIndex::feature_fps)
      .def("behaviors", &PyIndex::behaviors, "Every behaviour, as `behaviors --json`'s entries.")
      .def("query_take", &PyIndex::query_take, "path"_a, "A take file (*.take.csv) against the index.")
      .def("query_take_arrays", &PyIndex::query_take_arrays, "times"_a, "quaternions"_a, "angles"_a,
           py::kw_only(), "source"_a = "<arrays>", "A take given as arrays against the index.")
      .def("query_example", &PyIndex::query_example, "clip_path"_a, "start"_a = py::none(), "end"_a = py::none(),
           py::kw_only(), "asf"_a = py::none(), "bvh_unit"_a = py::none(), "animation"_a = py::none(),
           "mapping"_a = py::none(), "A motion clip (frames [start, end)) against the index.")
      .def("query_positions", &PyIndex::query_positions, "positions"_a, "joint_names"_a, "parents"_a, "fps"_a,
           py::kw_only(), "up"_a = "y", "end_sites"_a = py::none(), "mapping"_a = py::none(), "rest"_a = py::none(),
           "source"_a = "<positions>",
           "Joint world positions of any rig against the index; `rest` (joints x 3), the rig's rest pose, "
           "tells which way its pelvis faces.")
      .def("export", &PyIndex::export_behavior, "behavior_id"_a, "out_path"_a, "format"_a = py::none(),
           py::kw_only(), "overwrite"_a = false, "Writes a behaviour as BVH, FBX, glTF or glb; returns the path.")
      .def("preview", &PyIndex::preview, "behavior_id"_a, "A behaviour's joints and world positions.")
      .def("close", &PyIndex::close)
      .def("__enter__", [](py::object self) { return self; })
      .def("__exit__", [](PyIndex& self, const py::args&) { self.close(); });
}

}  // namespace ps::python
