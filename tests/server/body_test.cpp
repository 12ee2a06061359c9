// Request bodies that are not what the API expects are usage errors (HTTP 400) naming
// the field, never exceptions (which the server answered with 500).
#include <gtest/gtest.h>

#include "app/query.hpp"
#include "server/body.hpp"

namespace ps::server {
namespace {

using nlohmann::json;

// Two samples 17,000 s apart: 340 bytes that once held the query lock for a minute.
std::string long_take_text() {
  Take take;
  take.times_s = {0.0, 1000.0};
  take.poses = {PuppetPose{}, PuppetPose{}};
  return format_take(take);
}

TEST(Body, InvalidUtf8IsAUsageErrorThatStillDumps) {
  const std::string text = "{\"take\": \"\xff\xfe\", \"method\": \"dtw\"}";
  auto body = parse_json_body(text);
  ASSERT_FALSE(body);
  EXPECT_EQ(body.error().kind, ErrorKind::usage);
  EXPECT_NO_THROW((void)dump_json(json{{"error", body.error().describe()}}));
  EXPECT_FALSE(parse_json_body("[1, 2]"));
  EXPECT_FALSE(parse_json_body(""));
}

TEST(Body, DumpReplacesBytesThatAreNotUtf8) {
  const std::string out = dump_json(json{{"description", "caf\xe9"}});
  EXPECT_NE(out.find("caf\xef\xbf\xbd"), std::string::npos) << out;
}

TEST(Body, WrongTypesNameTheField) {
  auto name = body_take(json{{"take", "x"}, {"name", 5}});
  ASSERT_FALSE(name);
  EXPECT_EQ(name.error().kind, ErrorKind::usage);
  EXPECT_NE(name.error().describe().find("\"name\""), std::string::npos);

  for (const auto& [field, value] : std::vector<std::pair<std::string, json>>{
           {"top", 1e300}, {"top", 2.5}, {"top", "5"}, {"top", -3}, {"top", 18446744073709551615ull},
           {"jvh", 1}, {"one_skeleton", "yes"}, {"method", 5}, {"limbs", json::array()},
           {"candidates", "all"}, {"candidates", -2}, {"candidates", 2.5}, {"candidates", 18446744073709551615ull}}) {
    auto settings = query_settings_from_json(json{{field, value}});
    ASSERT_FALSE(settings) << field << " " << value.dump();
    EXPECT_EQ(settings.error().kind, ErrorKind::usage);
    EXPECT_NE(settings.error().describe().find(field), std::string::npos) << settings.error().describe();
  }
  auto fine = query_settings_from_json(json{{"top", 5}, {"jvh", false}, {"method", "dtw"}, {"candidates", 0}});
  ASSERT_TRUE(fine) << fine.error().describe();
  EXPECT_EQ(fine->top, 5);
  EXPECT_FALSE(fine->jvh);
  EXPECT_EQ(fine->candidates, 0);
  EXPECT_EQ(query_settings_from_json(json::object())->candidates, -1);  // automatic by default

  auto frames = body_frames(json{{"frames", json::array({json{{"angles", "no"}}})}});
  ASSERT_FALSE(frames);
  EXPECT_NE(frames.error().describe().find("frames[0]"), std::string::npos);
  auto range = body_time_range(json{{"from_s", "then"}}, 10.0);
  ASSERT_FALSE(range);
  EXPECT_NE(range.error().describe().find("from_s"), std::string::npos);
}

TEST(Body, TakeLongerThanAQueryIsRefusedBeforeResampling) {
  const std::string text = long_take_text();
  EXPECT_LT(text.size(), 1000u);
  auto take = body_take(json{{"take", text}, {"name", "long.take.csv"}});
  ASSERT_FALSE(take);
  EXPECT_EQ(take.error().kind, ErrorKind::bad_input);
  const std::string message = take.error().describe();
  EXPECT_NE(message.find("long.take.csv"), std::string::npos) << message;
  EXPECT_NE(message.find("1000.0 s"), std::string::npos) << message;
  EXPECT_NE(message.find("120 s"), std::string::npos) << message;
  // Just at the limit is a query.
  Take fits;
  fits.times_s = {0.0, kMaxQuerySeconds};
  fits.poses = {PuppetPose{}, PuppetPose{}};
  EXPECT_TRUE(check_query_duration(fits));
}

}  // namespace
}  // namespace ps::server
