// A web server over a small real index (CMU subject 14), on a free loopback port,
// with a static folder that has a secret beside it, and a client for it.
#pragma once

#include <gtest/gtest.h>

#include <unistd.h>

#include <fstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "app/import.hpp"
#include "core/file.hpp"
#include "io/motion_file.hpp"
#include "puppet/retarget.hpp"
#include "puppet/take_file.hpp"
#include "support/data.hpp"
#include "server/server.hpp"

// After Eigen: <resolv.h>, which it pulls in, defines a macro `_res`.
#include <httplib.h>

namespace ps::server::test {

inline constexpr const char* kSecret = "the secret beside the page";

class ServerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::filesystem::temp_directory_path() / ("ps_server_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_ / "page" / "sub");
    ImportSettings settings;
    settings.inputs = {ps::test::cmu("asf-amc/14")};
    settings.db = dir_ / "index.db";
    settings.descriptions = ps::test::cmu("index.tsv");
    const auto report = run_import(settings, nullptr);
    ASSERT_TRUE(report) << report.error().describe();
    ASSERT_EQ(report->failed, 0);

    std::ofstream(dir_ / "page" / "index.html") << "<meta name=\"ps-token\" content=\"%PUPPETSEARCH_TOKEN%\">";
    std::ofstream(dir_ / "page" / "sub" / "app.js") << "export const x = 1;";
    std::ofstream(dir_ / "secret.txt") << kSecret;
    std::filesystem::create_symlink(dir_ / "secret.txt", dir_ / "page" / "secret-link.txt");
    std::filesystem::create_symlink(dir_, dir_ / "page" / "up");

    ServeOptions options;
    options.db = dir_ / "index.db";
    options.static_dir = dir_ / "page";
    options.port = 0;
    options.max_upload_bytes = 512 * 1024;
    auto server = WebServer::create(options);
    ASSERT_TRUE(server) << server.error().describe();
    server_ = std::move(*server);
    ASSERT_TRUE(server_->bind());
    thread_ = std::thread([] { EXPECT_TRUE(server_->run()); });
    // Wait until it accepts connections.
    for (int i = 0; i < 200; ++i) {
      if (client().Get("/api/info")) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  static void TearDownTestSuite() {
    if (server_) server_->stop();
    if (thread_.joinable()) thread_.join();
    server_.reset();
    std::filesystem::remove_all(dir_);
  }

  static httplib::Client client() {
    httplib::Client c("127.0.0.1", server_->port());
    c.set_url_encode(false);  // send paths exactly as the tests write them
    c.set_read_timeout(30, 0);
    return c;
  }
  static std::string origin() { return "http://127.0.0.1:" + std::to_string(server_->port()); }
  // What the page sends with a POST.
  static httplib::Headers post_headers() {
    return {{"Origin", origin()}, {kTokenHeader, server_->token()}};
  }
  static httplib::Result post(const std::string& path, const nlohmann::json& body) {
    return client().Post(path.c_str(), post_headers(), body.dump(), "application/json");
  }

  // A take fitted to one of the index's behaviours, as a take file's text.
  static std::string take_text_of(const nlohmann::json& behavior) {
    auto clip = read_motion(behavior["clip"].get<std::string>());
    EXPECT_TRUE(clip);
    auto part = slice(*clip, behavior["start_frame"].get<int>(), behavior["end_frame"].get<int>());
    EXPECT_TRUE(part);
    auto take = take_from_human_clip(*part);
    EXPECT_TRUE(take) << take.error().describe();
    return format_take(*take);
  }

  static nlohmann::json behaviors() {
    auto res = client().Get("/api/behaviors");
    EXPECT_TRUE(res);
    EXPECT_EQ(res->status, 200);
    return nlohmann::json::parse(res->body);
  }

  static inline std::filesystem::path dir_;
  static inline std::unique_ptr<WebServer> server_;
  static inline std::thread thread_;
};

}  // namespace ps::server::test
