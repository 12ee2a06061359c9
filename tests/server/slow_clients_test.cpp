// Slow and stalled clients cannot hold the server: a request must arrive within its
// deadline, the slowest reader is cut when every worker is busy, and live streams are
// capped (503 beyond). Once eight such clients blocked every other request.
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>

#include <atomic>

#include "server/server_fixture.hpp"

namespace ps::server::test {
namespace {

int connect_to(int port) {
  const int sock = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  EXPECT_EQ(::connect(sock, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  return sock;
}

void send_text(int sock, const std::string& text) { (void)::send(sock, text.data(), text.size(), MSG_NOSIGNAL); }

// The first line of the answer, waiting up to 5 s.
std::string status_line(int sock) {
  std::string got;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (got.find("\r\n") == std::string::npos && std::chrono::steady_clock::now() < until) {
    pollfd p{sock, POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    char c;
    if (::recv(sock, &c, 1, 0) <= 0) break;
    got += c;
  }
  return got;
}

// Closed by the server: readable with nothing (or an error) to read.
bool closed_by_server(int sock) {
  pollfd p{sock, POLLIN, 0};
  if (::poll(&p, 1, 0) <= 0) return false;
  char buffer[256];
  return ::recv(sock, buffer, sizeof buffer, MSG_DONTWAIT) <= 0;
}

TEST_F(ServerTest, SlowClientsAndStreamsDoNotDelayOthers) {
  ServeOptions options;
  options.db = dir_ / "index.db";
  options.static_dir = dir_ / "page";
  options.port = 0;
  options.limits.workers = 8;  // httplib's old pool: the streams and slow clients fill it
  options.limits.request_deadline = std::chrono::milliseconds(3000);
  options.limits.keep_alive = std::chrono::milliseconds(2000);
  auto created = WebServer::create(options);
  ASSERT_TRUE(created) << created.error().describe();
  auto& server = *created;
  ASSERT_TRUE(server->bind());
  std::thread thread([&] { EXPECT_TRUE(server->run()); });
  const int port = server->port();
  httplib::Client c("127.0.0.1", port);
  c.set_read_timeout(10, 0);
  for (int i = 0; i < 200 && !c.Get("/api/info"); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));

  const std::string host = "Host: 127.0.0.1:" + std::to_string(port) + "\r\n";
  std::vector<int> streams;
  int open_streams = 0, refused_streams = 0;
  for (int i = 0; i < 8; ++i) {
    streams.push_back(connect_to(port));
    send_text(streams.back(), "GET /api/live/stream HTTP/1.1\r\n" + host + "\r\n");
    const std::string line = status_line(streams.back());
    open_streams += line.find(" 200 ") != std::string::npos;
    refused_streams += line.find(" 503 ") != std::string::npos;
  }
  EXPECT_EQ(open_streams, 4);
  EXPECT_EQ(refused_streams, 4);

  std::vector<int> slow;
  for (int i = 0; i < 12; ++i) {
    slow.push_back(connect_to(port));
    send_text(slow.back(), "GET /api/info HTTP/1.1\r\nHo");
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  auto timed_get = [&] {
    const auto started = std::chrono::steady_clock::now();
    auto res = c.Get("/api/info");
    EXPECT_TRUE(res);
    if (res) {
      EXPECT_EQ(res->status, 200);
    }
    return std::chrono::steady_clock::now() - started;
  };
  EXPECT_LT(timed_get(), std::chrono::seconds(2));

  // A header byte a second: never silent for a read time-out, yet cut at the deadline.
  std::size_t closed = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(9);
  while (closed < slow.size() && std::chrono::steady_clock::now() < until) {
    closed = 0;
    for (const int sock : slow) {
      if (closed_by_server(sock)) {
        ++closed;
      } else {
        send_text(sock, "s");
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  }
  EXPECT_EQ(closed, slow.size());
  EXPECT_LT(timed_get(), std::chrono::seconds(2));

  for (const int sock : slow) ::close(sock);
  for (const int sock : streams) ::close(sock);
  server->stop();
  thread.join();
}

// Queries run one at a time. Many posted at once may not all wait for the query lock
// (each would hold a worker): beyond limits.max_queued_queries they are answered 503
// at once, and the server still answers others.
TEST_F(ServerTest, QueriesBeyondTheQueueAreRefusedWithBusy) {
  ServeOptions options;
  options.db = dir_ / "index.db";
  options.static_dir = dir_ / "page";
  options.port = 0;
  options.limits.max_queued_queries = 1;
  auto created = WebServer::create(options);
  ASSERT_TRUE(created) << created.error().describe();
  auto& server = *created;
  ASSERT_TRUE(server->bind());
  std::thread thread([&] { EXPECT_TRUE(server->run()); });
  const int port = server->port();
  auto make_client = [&] {
    httplib::Client c("127.0.0.1", port);
    c.set_read_timeout(60, 0);
    return c;
  };
  for (int i = 0; i < 200 && !make_client().Get("/api/info"); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  // Each query a minute of a real behaviour's motion, looped: long enough to overlap.
  auto take = parse_take(take_text_of(behaviors()[0]), "behaviour.take.csv");
  ASSERT_TRUE(take);
  Take minute;
  for (int k = 0; minute.times_s.empty() || minute.times_s.back() < 60; ++k) {
    const double t = k / 60.0;
    minute.times_s.push_back(t);
    minute.poses.push_back(take->poses[static_cast<std::size_t>(k) % take->poses.size()]);
  }
  const std::string body = nlohmann::json{{"take", format_take(minute)}, {"name", "minute.take.csv"}}.dump();
  const httplib::Headers headers = {{"Origin", "http://127.0.0.1:" + std::to_string(port)},
                                    {kTokenHeader, server->token()}};
  std::atomic<int> answered{0}, busy{0};
  std::vector<std::thread> posters;
  for (int i = 0; i < 8; ++i) {
    posters.emplace_back([&] {
      auto res = make_client().Post("/api/query", headers, body, "application/json");
      ASSERT_TRUE(res);
      if (res->status == 200) ++answered;
      if (res->status == 503) {
        EXPECT_NE(res->body.find("busy"), std::string::npos) << res->body;
        ++busy;
      }
    });
  }
  const auto started = std::chrono::steady_clock::now();
  auto info = make_client().Get("/api/info");
  EXPECT_LT(std::chrono::steady_clock::now() - started, std::chrono::seconds(2));
  ASSERT_TRUE(info);
  EXPECT_EQ(info->status, 200);
  for (auto& poster : posters) poster.join();
  EXPECT_GE(answered.load(), 1);
  EXPECT_GE(busy.load(), 1);
  EXPECT_EQ(answered.load() + busy.load(), 8);
  server->stop();
  thread.join();
}

}  // namespace
}  // namespace ps::server::test
