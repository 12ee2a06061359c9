// Listening beyond loopback, clients of other machines need the access key (once as
// ?key=, then as an HttpOnly cookie): the page's token alone opened the whole API to
// anyone who could send "Host: localhost". Loopback clients need nothing.
#include <ifaddrs.h>
#include <netinet/in.h>
#include <arpa/inet.h>

#include "server/security.hpp"
#include "server/server_fixture.hpp"

namespace ps::server::test {
namespace {

TEST(AccessKey, DecidedByThePeerAddressAndTheKey) {
  const std::string key = "0123456789abcdef0123456789abcdef";
  // Loopback server, or loopback peer: allowed whatever the key.
  EXPECT_EQ(remote_access("192.168.1.5", false, "", "", key), Access::allowed);
  for (const char* peer : {"127.0.0.1", "127.3.4.5", "::1", "::ffff:127.0.0.1"}) {
    EXPECT_EQ(remote_access(peer, true, "", "", key), Access::allowed) << peer;
  }
  for (const char* peer : {"192.168.1.5", "10.0.0.2", "::ffff:192.168.1.5", "fe80::1", ""}) {
    EXPECT_EQ(remote_access(peer, true, "", "", key), Access::refused) << peer;
    EXPECT_EQ(remote_access(peer, true, "a=1; ps_key=wrong", "nope", key), Access::refused) << peer;
    EXPECT_EQ(remote_access(peer, true, "", key, key), Access::key_given) << peer;
    EXPECT_EQ(remote_access(peer, true, "a=1; ps_key=" + key + "; b=2", "", key), Access::allowed) << peer;
    EXPECT_EQ(remote_access(peer, true, "ps_key=", "", ""), Access::refused) << peer;  // no empty key
  }
  const std::string cookie = key_cookie(key);
  EXPECT_NE(cookie.find("HttpOnly"), std::string::npos);
  EXPECT_NE(cookie.find("SameSite=Strict"), std::string::npos);
}

// This machine's first IPv4 address that is not loopback, if it has one.
std::string outside_address() {
  ifaddrs* list = nullptr;
  if (::getifaddrs(&list) != 0) return {};
  std::string found;
  for (const ifaddrs* a = list; a != nullptr && found.empty(); a = a->ifa_next) {
    if (a->ifa_addr == nullptr || a->ifa_addr->sa_family != AF_INET) continue;
    char text[INET_ADDRSTRLEN];
    const auto* in = reinterpret_cast<const sockaddr_in*>(a->ifa_addr);
    if (::inet_ntop(AF_INET, &in->sin_addr, text, sizeof text) != nullptr && !is_loopback_address(text)) found = text;
  }
  ::freeifaddrs(list);
  return found;
}

TEST_F(ServerTest, ClientsOfOtherAddressesNeedTheKeyBeyondLoopback) {
  const std::string address = outside_address();
  if (address.empty()) GTEST_SKIP() << "no address but loopback on this machine";
  ServeOptions options;
  options.db = dir_ / "index.db";
  options.static_dir = dir_ / "page";
  options.port = 0;
  options.host = "0.0.0.0";
  auto created = WebServer::create(options);
  ASSERT_TRUE(created) << created.error().describe();
  auto& server = *created;
  ASSERT_FALSE(server->access_key().empty());
  ASSERT_TRUE(server->bind());
  std::thread thread([&] { EXPECT_TRUE(server->run()); });
  httplib::Client local("127.0.0.1", server->port());
  for (int i = 0; i < 200 && !local.Get("/api/info"); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  auto res = local.Get("/api/info");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);  // loopback: as before

  // Connecting to this machine's outside address: the peer is that address.
  httplib::Client remote(address, server->port());
  for (const char* path : {"/api/info", "/", "/api/behaviors", "/?key=wrong"}) {
    auto refused = remote.Get(path, {{"Host", "localhost"}});
    ASSERT_TRUE(refused);
    EXPECT_EQ(refused->status, 401) << path;
    EXPECT_EQ(refused->body.find(server->token()), std::string::npos);
  }
  auto given = remote.Get(("/?key=" + server->access_key()).c_str());
  ASSERT_TRUE(given);
  EXPECT_EQ(given->status, 302);
  const std::string cookie = given->get_header_value("Set-Cookie");
  EXPECT_NE(cookie.find(server->access_key()), std::string::npos);
  EXPECT_NE(cookie.find("HttpOnly"), std::string::npos);
  const httplib::Headers with_cookie = {{"Cookie", std::string(kKeyCookie) + "=" + server->access_key()}};
  auto page = remote.Get("/", with_cookie);
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->body.find(server->token()), std::string::npos);
  auto info = remote.Get("/api/info", with_cookie);
  ASSERT_TRUE(info);
  EXPECT_EQ(info->status, 200);
  server->stop();
  thread.join();
}

}  // namespace
}  // namespace ps::server::test
