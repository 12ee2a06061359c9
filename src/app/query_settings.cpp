#include "app/query_settings.hpp"

#include <algorithm>
#include <cstdint>
#include <string_view>

#include "app/query.hpp"
#include "index/index.hpp"

namespace ps {

Status QuerySettings::validate() const {
  const auto names = metric_names();
  if (std::find(names.begin(), names.end(), method) == names.end()) {
    std::string known;
    for (const auto name : names) known += (known.empty() ? "" : ", ") + std::string(name);
    return make_error(ErrorKind::usage, "unknown method '{}' (known: {})", method, known);
  }
  if (top < 1 || top > kMaxTop) {
    return make_error(ErrorKind::usage, "top must be between 1 and {}, got {}", kMaxTop, top);
  }
  if (candidates < -1 || candidates > kMaxCandidates) {
    return make_error(ErrorKind::usage, "candidates must be -1 (auto), 0 (off) or a count, got {}", candidates);
  }
  if (threads < 1 || threads > 256) {
    return make_error(ErrorKind::usage, "threads must be between 1 and 256, got {}", threads);
  }
  if (limbs.mode == LimbChoice::Mode::listed && limbs.limbs.empty()) {
    return make_error(ErrorKind::usage, "no limb listed");
  }
  // The index stores this many PCA components per behaviour (index.hpp).
  if (retrieval.subspace_dims < 1 || retrieval.subspace_dims > kPcaComponentsStored) {
    return make_error(ErrorKind::usage,
                      "subspace dimensions must be between 1 and {} (what the index stores), got {}",
                      kPcaComponentsStored, retrieval.subspace_dims);
  }
  return retrieval.validate();
}

std::vector<std::string> answerable_methods(const LoadedIndex& index) {
  std::vector<std::string> out;
  for (const auto name : metric_names()) {
    auto metric = make_metric(name, RetrievalSettings{});
    if (metric && index.set && (*metric)->check(*index.set)) out.emplace_back(name);
  }
  return out;
}

namespace {

// Each field's own type only: nlohmann's conversions would turn 1e300 into an int
// (undefined) or 1.5 into true.
Error bad_type(const char* field, const char* wanted, const nlohmann::json& value) {
  return make_error(ErrorKind::usage, "bad query option \"{}\": must be {}, not {}", field, wanted,
                    value.type_name());
}

}  // namespace

Expected<QuerySettings> query_settings_from_json(const nlohmann::json& body) {
  QuerySettings settings;
  if (!body.is_object()) return make_error(ErrorKind::usage, "the query options must be a JSON object");
  for (const char* field : {"method", "limbs"}) {
    const auto it = body.find(field);
    if (it == body.end()) continue;
    if (!it->is_string()) return bad_type(field, "a string", *it);
    if (std::string_view(field) == "method") {
      settings.method = it->get<std::string>();
    } else {
      auto limbs = LimbChoice::parse(it->get_ref<const std::string&>());
      if (!limbs) return limbs.take_error();
      settings.limbs = std::move(*limbs);
    }
  }
  for (const char* field : {"jvh", "one_skeleton"}) {
    const auto it = body.find(field);
    if (it == body.end()) continue;
    if (!it->is_boolean()) return bad_type(field, "true or false", *it);
    (std::string_view(field) == "jvh" ? settings.jvh : settings.one_skeleton) = it->get<bool>();
  }
  if (const auto it = body.find("top"); it != body.end()) {
    if (!it->is_number_integer()) return bad_type("top", "a whole number", *it);
    const bool fits = it->is_number_unsigned() ? it->get<std::uint64_t>() <= static_cast<std::uint64_t>(kMaxTop)
                                               : it->get<std::int64_t>() >= 1 && it->get<std::int64_t>() <= kMaxTop;
    if (!fits) return make_error(ErrorKind::usage, "top must be between 1 and {}, got {}", kMaxTop, it->dump());
    settings.top = static_cast<int>(it->get<std::int64_t>());
  }
  if (const auto it = body.find("candidates"); it != body.end()) {
    if (!it->is_number_integer()) return bad_type("candidates", "a whole number", *it);
    const bool fits = it->is_number_unsigned()
                          ? it->get<std::uint64_t>() <= static_cast<std::uint64_t>(kMaxCandidates)
                          : it->get<std::int64_t>() >= -1 && it->get<std::int64_t>() <= kMaxCandidates;
    if (!fits) {
      return make_error(ErrorKind::usage, "candidates must be -1 (auto), 0 (off) or a count, got {}", it->dump());
    }
    settings.candidates = static_cast<int>(it->get<std::int64_t>());
  }
  if (auto valid = settings.validate(); !valid) return valid.take_error();
  return settings;
}

nlohmann::json query_settings_json(const QuerySettings& settings) {
  return {{"method", settings.method},
          {"jvh", settings.jvh},
          {"limbs", settings.limbs.text()},
          {"top", settings.top},
          {"one_skeleton", settings.one_skeleton}};
}

}  // namespace ps
