// What the web page's previews need beyond a behaviour's features: where its body
// goes, so that walks travel and jumps rise.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "app/query.hpp"
#include "core/error.hpp"
#include "index/index.hpp"

namespace ps {

// Behaviour `id`'s root path at the index's rate, `frames` rows (its stored features'
// count; the last row repeats if the source gives fewer): x, y, z in metres and the
// heading in radians about +Y. x, z and the heading are relative to its first frame
// (it starts at the origin facing +Z); y is the root's height above the lowest foot
// of the whole behaviour. Read from the behaviour's source clip.
Expected<Eigen::MatrixX4f> behavior_root_path(const LoadedIndex& loaded, const Index& index,
                                              std::int64_t id, int frames);

}  // namespace ps
