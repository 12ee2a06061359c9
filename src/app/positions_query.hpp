// Querying by the joint positions of any rig (features/positions_features.hpp): what
// the Python module's query_positions and the Blender add-on's "search with my
// action" run, the same checks as an example clip's and the index's frame rate.
#pragma once

#include "app/query.hpp"
#include "features/positions_features.hpp"

namespace ps {

// Query features (frames x 42 at the index's rate) of `rig`, whose world's up is `up`.
// Usage errors, naming rig.source, for a query shorter than kMinQuerySeconds or longer
// than kMaxQuerySeconds (checked before resampling), as example_features says them.
Expected<FeatureMatrix> positions_query_features(const LoadedIndex& index, const JointPositions& rig,
                                                 const Vec3& up, const JointMapping* mapping = nullptr);

}  // namespace ps
