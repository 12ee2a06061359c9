// The page's view of a query: the behaviours it may rank (a filter by words, duration
// and source format, combined with the performance: tags alone fail, but they narrow),
// and each hit explained in terms people judge by (retrieval/explain.hpp).
#pragma once

#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/query.hpp"
#include "core/error.hpp"

namespace ps::server {

struct ResultFilter {
  std::vector<std::string> words;  // lower case; each must occur in the description or clip path
  double min_s = 0;
  double max_s = std::numeric_limits<double>::infinity();
  std::string source;  // a clip extension without the dot ("amc", "bvh"); empty: any
  bool active() const {
    return !words.empty() || min_s > 0 || max_s < std::numeric_limits<double>::infinity() || !source.empty();
  }
  bool passes(const BehaviorEntry& behavior) const;
};

// The body's optional "filter": {text?, min_s?, max_s?, source?}; a usage error naming
// the field that is of the wrong type or out of range.
Expected<ResultFilter> body_filter(const nlohmann::json& body);

// The body's optional "explain" (default true): false leaves the explanation out, for
// the page's queries while a performance goes on (quicker; the final one explains).
Expected<bool> body_explain(const nlohmann::json& body);

// Runs `query` (a ranking with the given top) so that `top` hits passing `filter` come
// back, renumbered 1..: first over a few times `top`, then over everything when the
// filter is narrow.
Expected<std::vector<QueryHit>> filtered_query(
    const std::function<Expected<std::vector<QueryHit>>(int top)>& query, const ResultFilter& filter, int top);


}  // namespace ps::server
