#include "retrieval/metric.hpp"

namespace ps {

Expected<std::unique_ptr<Metric>> make_metric(std::string_view name,
                                              const RetrievalSettings& settings) {
  if (auto valid = settings.validate(); !valid) return valid.take_error();
  if (name == "dtw") return make_dtw_metric(settings);
  if (name == "sm-pca") return make_sm_pca_metric(settings);
  if (name == "msm") return make_msm_metric(settings);
  if (name == "dspm-pca") return make_dspm_pca_metric(settings);
  if (name == "sm-gplvm") return make_sm_gplvm_metric(settings);
  if (name == "dspm-gplvm") return make_dspm_gplvm_metric(settings);
  if (auto fused = make_fused_metric(name, settings)) return fused;
  return make_error(ErrorKind::usage,
                    "unknown metric '{}' (expected dtw, sm-pca, msm, dspm-pca, sm-gplvm, "
                    "dspm-gplvm, fuse-dtw-msm or fuse-dspm-msm)", name);
}

}  // namespace ps
