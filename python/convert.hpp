// Values between the library and Python: JSON (the command line's --json output, so
// results compare equal to it), takes, clips as joint positions, numpy arrays, and
// query settings from keyword arguments.
#pragma once

#include <string>

#include <nlohmann/json.hpp>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "app/query_settings.hpp"
#include "features/feature_joints.hpp"
#include "puppet/take_file.hpp"
#include "skeleton/clip.hpp"

namespace ps::python {

namespace py = pybind11;
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// The JSON as Python objects, through Python's json module: numbers and keys exactly
// as json.loads reads the command line's output.
py::object to_python(const nlohmann::json& value);

// {"times": (n,), "quaternions": (n, 4) w x y z, "angles": (n, 14) degrees in the
// take file's column order}, float64.
py::dict take_dict(const Take& take);
// The same arrays as a take, checked as a take file is (validate_take's bad_input
// error naming `source`).
Take take_from_arrays(const DoubleArray& times, const DoubleArray& quaternions, const DoubleArray& angles,
                      const std::string& source);

// A clip's joints and their world positions per frame, float32 (frames, joints, 3)
// metres: joint_names, parents, end_sites, fps, positions, format, source, and up ("y",
// "z", ... the axis its features take as up; None if it is not a humanoid) and
// feature_joints (feature_joints_dict, found with `mapping`, which may be null; None
// if it is not a humanoid).
py::dict motion_dict(const Clip& clip, const JointMapping* mapping = nullptr);

// {"root": joint, "neck": joint, ...}: each feature joint's skeleton joint, or, with
// `input_of_joint`, that joint's input index (None for a joint no input is).
py::dict feature_joints_dict(const FeatureJointMap& map, const std::vector<int>& input_of_joint = {});

// QuerySettings from keyword arguments: method, top, threads, jvh, limbs ("auto", "all",
// "left_arm,right_arm" or a list of limb names), exact, samples, dims, seed,
// one_skeleton. An unknown keyword is a TypeError; a bad value the CLI's usage error.
QuerySettings query_settings(const py::kwargs& kwargs);

// A joint mapping from None, a dict (feature joint -> skeleton joint) or a JSON file path.
bool joint_mapping(const py::object& value, JointMapping& out);

}  // namespace ps::python
