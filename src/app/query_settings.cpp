#include "app/query_settings.hpp"

#include <algorithm>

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

Expected<QuerySettings> query_settings_from_json(const nlohmann::json& body) {
  QuerySettings settings;
  const char* field = "";
  try {
    field = "method";
    settings.method = body.value(field, settings.method);
    field = "jvh";
    settings.jvh = body.value(field, settings.jvh);
    field = "top";
    settings.top = body.value(field, settings.top);
    field = "one_skeleton";
    settings.one_skeleton = body.value(field, settings.one_skeleton);
    field = "limbs";
    if (body.contains(field)) {
      auto limbs = LimbChoice::parse(body[field].get<std::string>());
      if (!limbs) return limbs.take_error();
      settings.limbs = std::move(*limbs);
    }
  } catch (const nlohmann::json::exception& e) {
    return make_error(ErrorKind::usage, "bad query option \"{}\": {}", field, e.what());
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
