// The web server's request checks as pure functions: Host and Origin headers, and
// URL paths mapped onto the static folder.
#include <gtest/gtest.h>

#include <unistd.h>

#include <fstream>

#include "server/security.hpp"

namespace ps::server {
namespace {

TEST(HostHeader, OnlyTheServersOwnNamesWithOrWithoutItsPort) {
  const auto names = allowed_host_names("127.0.0.1");
  for (const char* host : {"localhost", "localhost:8080", "127.0.0.1", "127.0.0.1:8080", "[::1]",
                           "[::1]:8080", "LocalHost:8080"}) {
    EXPECT_TRUE(host_header_allowed(host, names, 8080)) << host;
  }
  for (const char* host : {"", "evil.example", "evil.example:8080", "localhost:8081", "localhost:",
                           "localhost.evil.example", "127.0.0.2", "::1", "[::1]:80", "127.0.0.1:8080:8080",
                           "localhost:8080/", "0.0.0.0:8080"}) {
    EXPECT_FALSE(host_header_allowed(host, names, 8080)) << host;
  }
}

TEST(HostHeader, ASpecificBindAddressIsAlsoAllowed) {
  const auto names = allowed_host_names("192.168.1.20");
  EXPECT_TRUE(host_header_allowed("192.168.1.20:9000", names, 9000));
  EXPECT_FALSE(host_header_allowed("192.168.1.21:9000", names, 9000));
  // A wildcard bind adds nothing: the names stay the loopback ones.
  EXPECT_EQ(allowed_host_names("0.0.0.0").size(), 3u);
}

TEST(OriginHeader, SameOriginOnly) {
  const auto names = allowed_host_names("127.0.0.1");
  EXPECT_TRUE(origin_allowed("http://localhost:8080", names, 8080));
  EXPECT_TRUE(origin_allowed("http://127.0.0.1:8080", names, 8080));
  for (const char* origin : {"", "null", "https://localhost:8080", "http://evil.example",
                             "http://localhost:8081", "http://localhost:8080/x", "file://"}) {
    EXPECT_FALSE(origin_allowed(origin, names, 8080)) << origin;
  }
}

class StaticPath : public ::testing::Test {
 protected:
  void SetUp() override {
    base_ = std::filesystem::temp_directory_path() / ("ps_server_static_" + std::to_string(::getpid()));
    std::filesystem::remove_all(base_);
    std::filesystem::create_directories(base_ / "root" / "sub");
    std::ofstream(base_ / "root" / "index.html") << "page";
    std::ofstream(base_ / "root" / "sub" / "a.js") << "a";
    std::ofstream(base_ / "secret.txt") << "secret";
    std::filesystem::create_symlink(base_ / "secret.txt", base_ / "root" / "out.txt");
    std::filesystem::create_symlink(base_, base_ / "root" / "outdir");
    std::filesystem::create_symlink(base_ / "root" / "sub" / "a.js", base_ / "root" / "in.js");
    root_ = std::filesystem::canonical(base_ / "root");
  }
  void TearDown() override { std::filesystem::remove_all(base_); }
  std::filesystem::path base_, root_;
};

TEST_F(StaticPath, PlainPathsInsideTheFolder) {
  EXPECT_EQ(static_file_path(root_, "/"), root_ / "index.html");
  EXPECT_EQ(static_file_path(root_, "/sub/a.js"), root_ / "sub" / "a.js");
  EXPECT_EQ(static_file_path(root_, "/missing.js"), root_ / "missing.js");
  // A symlink that stays inside is followed.
  EXPECT_EQ(static_file_path(root_, "/in.js"), root_ / "sub" / "a.js");
}

TEST_F(StaticPath, EveryWayOutIsRefused) {
  using namespace std::string_literals;
  for (const std::string& path :
       {"/../secret.txt"s, "/sub/../../secret.txt"s, "/sub/.."s, "/./index.html"s, "/%2e%2e/secret.txt"s,
        "/%2e%2e%5csecret.txt"s, "/..\\secret.txt"s, "/%252e%252e/secret.txt"s, "/index.html\0.png"s,
        "/out.txt"s, "/outdir/secret.txt"s, "/.hidden"s, "//etc/passwd"s, "/sub//a.js"s, "/sub/"s,
        ""s, "relative"s, "/C:/x"s}) {
    EXPECT_FALSE(static_file_path(root_, path)) << path;
  }
}

TEST(Token, RandomHexOfFixedLength) {
  const auto a = make_token();
  const auto b = make_token();
  EXPECT_EQ(a.size(), 32u);
  EXPECT_EQ(a.find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_NE(a, b);
}

}  // namespace
}  // namespace ps::server
