// Reading motion files and takes, and importing files into an index.
#include "motion.hpp"

#include <optional>

#include "app/import.hpp"
#include "convert.hpp"
#include "errors.hpp"
#include "features/positions_features.hpp"
#include "io/motion_file.hpp"

namespace ps::python {

namespace {

py::dict read_motion_file(const std::string& path, const py::object& animation, const py::object& asf,
                          const py::object& bvh_unit) {
  ReadOptions read;
  if (!animation.is_none()) read.animation = py::str(animation).cast<std::string>();
  if (!asf.is_none()) read.asf_path = py::str(asf).cast<std::string>();
  if (!bvh_unit.is_none()) read.bvh_unit_m = bvh_unit.cast<double>();
  std::optional<Expected<Clip>> clip;
  {
    py::gil_scoped_release release;
    clip.emplace(read_motion(path, read));
  }
  return motion_dict(unwrap(std::move(*clip)));
}

py::dict read_take_file(const std::string& path) {
  std::optional<Expected<Take>> take;
  {
    py::gil_scoped_release release;
    take.emplace(read_take(path));
  }
  return take_dict(unwrap(std::move(*take)));
}

void write_take_file(const std::string& path, const DoubleArray& times, const DoubleArray& quaternions,
                     const DoubleArray& angles) {
  const Take take = take_from_arrays(times, quaternions, angles, path);
  std::optional<Status> written;
  {
    py::gil_scoped_release release;
    written.emplace(write_take(take, path));
  }
  check(*written);
}

// The program's own joint finder (feature_joints.hpp) on a rig given by names,
// parents and one pose: {"root": i, "neck": i, ...}, indices into `names`.
py::dict feature_joints(const std::vector<std::string>& names, const std::vector<int>& parents,
                        const DoubleArray& pose, const py::object& end_sites, const py::object& mapping,
                        const std::string& source) {
  JointPositions rig;
  rig.names = names;
  rig.parents = parents;
  rig.source = source;
  rig.frames = 1;
  if (!end_sites.is_none()) {
    for (const auto& flag : end_sites) rig.end_sites.push_back(flag.cast<bool>() ? 1 : 0);
  }
  if (pose.ndim() != 2 || pose.shape(0) != static_cast<py::ssize_t>(names.size()) || pose.shape(1) != 3) {
    raise(file_error(ErrorKind::usage, source, "pose must have shape ({}, 3) for {} joint names", names.size(),
                     names.size()));
  }
  for (py::ssize_t j = 0; j < pose.shape(0); ++j) rig.positions_m.emplace_back(pose.at(j, 0), pose.at(j, 1), pose.at(j, 2));
  JointMapping map;
  const bool mapped = joint_mapping(mapping, map);
  std::vector<int> built_of_input;
  const Skeleton skeleton = unwrap(skeleton_from_positions(rig, built_of_input));
  auto found = map_feature_joints(skeleton, mapped ? &map : nullptr);
  if (!found) raise(with_context(found.take_error(), "", source));
  std::vector<int> input_of_built(static_cast<std::size_t>(skeleton.size()), -1);
  for (std::size_t j = 0; j < built_of_input.size(); ++j) input_of_built[static_cast<std::size_t>(built_of_input[j])] = static_cast<int>(j);
  return feature_joints_dict(*found, input_of_built);
}

const char* outcome_name(ImportProgress::Outcome outcome) {
  switch (outcome) {
    case ImportProgress::Outcome::imported: return "imported";
    case ImportProgress::Outcome::skipped: return "skipped";
    case ImportProgress::Outcome::failed: break;
  }
  return "failed";
}

py::dict import_files(const std::string& db, const std::vector<std::string>& paths, const py::object& descriptions,
                      const py::object& progress, int jobs, bool rebuild, bool gplvm) {
  ImportSettings settings;
  settings.db = db;
  for (const auto& p : paths) settings.inputs.emplace_back(p);
  if (!descriptions.is_none()) settings.descriptions = py::str(descriptions).cast<std::string>();
  settings.jobs = jobs;
  settings.rebuild = rebuild;
  settings.gplvm = gplvm;
  // The callback runs on the import's threads: it takes the GIL for each call, and
  // the first exception it raises is kept and raised when the import has finished.
  std::optional<py::error_already_set> callback_error;
  std::function<void(const ImportProgress&)> report = [](const ImportProgress&) {};
  if (!progress.is_none()) {
    report = [&](const ImportProgress& step) {
      py::gil_scoped_acquire acquire;
      if (callback_error) return;
      try {
        py::dict d;
        d["files_done"] = step.files_done;
        d["files_total"] = step.files_total;
        d["frames_done"] = step.frames_done;
        d["elapsed_s"] = step.elapsed_s;
        d["current"] = step.current;
        d["outcome"] = outcome_name(step.outcome);
        d["message"] = step.message;
        progress(d);
      } catch (py::error_already_set& error) {
        callback_error.emplace(std::move(error));
      }
    };
  }
  std::optional<Expected<ImportReport>> result;
  {
    py::gil_scoped_release release;
    result.emplace(run_import(settings, report));
  }
  if (callback_error) throw std::move(*callback_error);
  const ImportReport r = unwrap(std::move(*result));
  py::list errors;
  for (const Error& e : r.errors) errors.append(e.describe());
  py::dict out;
  out["files"] = r.files;
  out["imported"] = r.imported;
  out["skipped"] = r.skipped;
  out["failed"] = r.failed;
  out["behaviors"] = r.behaviors;
  out["frames"] = r.frames;
  out["seconds"] = r.seconds;
  out["gplvm_trained"] = r.gplvm_trained;
  out["errors"] = errors;
  return out;
}

}  // namespace

void register_motion(py::module_& m) {
  using namespace pybind11::literals;
  m.def("read_motion", &read_motion_file, "path"_a, "animation"_a = py::none(), py::kw_only(), "asf"_a = py::none(),
        "bvh_unit"_a = py::none(),
        "Reads a .bvh, .amc, .fbx, .gltf, .glb or .dae file into its joints' world positions.");
  m.def("feature_joints", &feature_joints, "joint_names"_a, "parents"_a, "pose"_a, py::kw_only(),
        "end_sites"_a = py::none(), "mapping"_a = py::none(), "source"_a = "<rig>",
        "Which joint of a rig (names, parents, one pose as joints x 3 world positions, e.g. its rest pose) is "
        "each feature joint and the root, found as import and query find them; `mapping` (a dict or a --map "
        "file) takes precedence. Returns {\"root\": index, \"neck\": index, ...}; a rig that is not a "
        "humanoid raises the same error as the command line.");
  m.def("read_take", &read_take_file, "path"_a, "Reads a take file (*.take.csv) into arrays.");
  m.def("write_take", &write_take_file, "path"_a, "times"_a, "quaternions"_a, "angles"_a,
        "Writes arrays as a take file.");
  m.def("import_files", &import_files, "db_path"_a, "paths"_a, "descriptions"_a = py::none(),
        "progress"_a = py::none(), py::kw_only(), "jobs"_a = 0, "rebuild"_a = false, "gplvm"_a = false,
        "Imports motion files (or folders) into an index, creating it if needed; returns a summary.");
}

}  // namespace ps::python
