#include "server/results.hpp"

#include <algorithm>
#include <atomic>
#include <optional>
#include <cctype>
#include <cmath>

#include "app/query_json.hpp"
#include "app/query_settings.hpp"

namespace ps::server {

namespace {

using nlohmann::json;

std::string lower(std::string_view text) {
  std::string out(text);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

constexpr std::size_t kMaxFilterText = 200;

}  // namespace

bool ResultFilter::passes(const BehaviorEntry& b) const {
  const double seconds = b.duration_s();
  if (seconds < min_s || seconds > max_s) return false;
  if (!source.empty() && behavior_format(b) != source) return false;
  if (words.empty()) return true;
  const std::string haystack = lower(b.description) + "\n" + lower(b.trial_description) + "\n" + lower(b.clip);
  return std::all_of(words.begin(), words.end(),
                     [&](const std::string& w) { return haystack.find(w) != std::string::npos; });
}

Expected<ResultFilter> body_filter(const json& body) {
  ResultFilter out;
  const auto it = body.find("filter");
  if (it == body.end() || it->is_null()) return out;
  if (!it->is_object()) return make_error(ErrorKind::usage, "\"filter\" must be an object {{text, min_s, max_s, source}}");
  const json& f = *it;
  if (const auto t = f.find("text"); t != f.end() && !t->is_null()) {
    if (!t->is_string()) return make_error(ErrorKind::usage, "\"filter.text\" must be a string");
    const auto& text = t->get_ref<const std::string&>();
    if (text.size() > kMaxFilterText) {
      return make_error(ErrorKind::usage, "\"filter.text\" is {} bytes; at most {}", text.size(), kMaxFilterText);
    }
    std::string word;
    for (const char c : lower(text) + " ") {
      if (std::isspace(static_cast<unsigned char>(c)) || c == ',') {
        if (!word.empty()) out.words.push_back(word);
        word.clear();
      } else {
        word += c;
      }
    }
  }
  for (const auto& [name, target] : {std::pair<const char*, double*>{"min_s", &out.min_s}, {"max_s", &out.max_s}}) {
    const auto v = f.find(name);
    if (v == f.end() || v->is_null()) continue;
    if (!v->is_number() || !std::isfinite(v->get<double>()) || v->get<double>() < 0) {
      return make_error(ErrorKind::usage, "\"filter.{}\" must be a number of seconds, 0 or more", name);
    }
    *target = v->get<double>();
  }
  if (out.min_s > out.max_s) {
    return make_error(ErrorKind::usage, "\"filter.min_s\" ({}) is above \"filter.max_s\" ({})", out.min_s, out.max_s);
  }
  if (const auto s = f.find("source"); s != f.end() && !s->is_null()) {
    if (!s->is_string()) return make_error(ErrorKind::usage, "\"filter.source\" must be a string (amc, bvh, or empty for any)");
    out.source = lower(s->get_ref<const std::string&>());
    if (out.source == "any") out.source.clear();
    if (out.source.size() > 16) return make_error(ErrorKind::usage, "\"filter.source\" is not a file format");
  }
  return out;
}

Expected<bool> body_explain(const json& body) {
  const auto it = body.find("explain");
  if (it == body.end() || it->is_null()) return true;
  if (!it->is_boolean()) return make_error(ErrorKind::usage, "\"explain\" must be true or false");
  return it->get<bool>();
}

Expected<std::vector<QueryHit>> filtered_query(
    const std::function<Expected<std::vector<QueryHit>>(int top)>& query, const ResultFilter& filter, int top) {
  if (!filter.active()) return query(top);
  for (int asked = std::min(kMaxTop, std::max(top * 20, 200));; asked = kMaxTop) {
    auto hits = query(asked);
    if (!hits) return hits;
    const bool everything = static_cast<int>(hits->size()) < asked || asked == kMaxTop;
    std::vector<QueryHit> kept;
    for (auto& hit : *hits) {
      if (!filter.passes(hit.behavior)) continue;
      hit.rank = static_cast<int>(kept.size()) + 1;
      kept.push_back(std::move(hit));
      if (static_cast<int>(kept.size()) == top) break;
    }
    if (static_cast<int>(kept.size()) == top || everything) return kept;
  }
}


}  // namespace ps::server
