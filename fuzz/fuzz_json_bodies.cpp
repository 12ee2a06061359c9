// libFuzzer target: one web API request body (server/body.hpp) through what the
// server does with it before any query: parse, settings, take (with the duration
// limit), frames and time range. Every refusal must be a usage or bad-input error with
// a message, and its JSON answer must dump.
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "server/body.hpp"

namespace {

void check(const ps::Error& error) {
  if (error.message.empty() || (error.kind != ps::ErrorKind::usage && error.kind != ps::ErrorKind::bad_input)) {
    std::abort();
  }
  (void)ps::server::dump_json(nlohmann::json{{"error", error.describe()}});
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto body = ps::server::parse_json_body(text);
  if (!body) {
    check(body.error());
    return 0;
  }
  if (auto settings = ps::query_settings_from_json(*body); !settings) check(settings.error());
  if (auto take = ps::server::body_take(*body); !take) check(take.error());
  if (auto frames = ps::server::body_frames(*body); !frames) check(frames.error());
  if (auto range = ps::server::body_time_range(*body, 100.0); !range) check(range.error());
  (void)ps::server::dump_json(*body);
  return 0;
}
