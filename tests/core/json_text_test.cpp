// json_text: JSON output that survives text which is not UTF-8.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/json_text.hpp"

namespace ps {
namespace {

TEST(JsonText, MalformedUtf8BecomesReplacementCharacters) {
  const nlohmann::json value = {{"path", "/data/caf\xE9.bvh"}, {"n", 1}};
  EXPECT_THROW((void)value.dump(), nlohmann::json::type_error);  // what used to abort
  EXPECT_EQ(json_text(value), "{\"n\":1,\"path\":\"/data/caf\xEF\xBF\xBD.bvh\"}");
  EXPECT_EQ(json_text(value, 2), "{\n  \"n\": 1,\n  \"path\": \"/data/caf\xEF\xBF\xBD.bvh\"\n}");
  EXPECT_EQ(nlohmann::json::parse(json_text(value))["path"], "/data/caf\xEF\xBF\xBD.bvh");
}

TEST(JsonText, ValidTextIsUnchanged) {
  const nlohmann::json value = {{"name", "\xC3\x96il_gauche"}, {"list", {1.5, "x"}}};
  EXPECT_EQ(json_text(value), value.dump());
  EXPECT_EQ(json_text(value, 2), value.dump(2));
}

}  // namespace
}  // namespace ps
