// `puppetsearch serve` as a program: prints its URL, warns when not on loopback,
// answers, stops cleanly on SIGINT; a missing index is a clear error; a port already
// in use is refused.
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>

#include <netinet/in.h>
#include <sys/socket.h>

#include "cli/run_cli.hpp"
#include "server/child_process.hpp"
#include "server/server_fixture.hpp"

namespace ps::server::test {
namespace {

struct Served {
  pid_t pid = -1;
  std::string output;  // stdout and stderr, up to the URL line
  std::string url;
};

// Starts the program and reads its output until it prints the URL (or 30 s pass).
Served start_serve(const std::vector<std::string>& args) {
  int fds[2];
  EXPECT_EQ(::pipe(fds), 0);
  // Built before fork: the child of a threaded process may only exec.
  std::vector<char*> argv{const_cast<char*>(PUPPETSEARCH_CLI)};
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  Served served;
  served.pid = ::fork();
  if (served.pid == 0) {
    ::dup2(fds[1], 1);
    ::dup2(fds[1], 2);
    ::close(fds[0]);
    ::execv(PUPPETSEARCH_CLI, argv.data());
    ::_exit(127);
  }
  ::close(fds[1]);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (served.url.empty() && std::chrono::steady_clock::now() < deadline) {
    pollfd p{fds[0], POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    char buffer[512];
    const auto got = ::read(fds[0], buffer, sizeof buffer);
    if (got <= 0) break;
    served.output.append(buffer, static_cast<std::size_t>(got));
    if (const auto at = served.output.find("http://"); at != std::string::npos) {
      const auto end = served.output.find('\n', at);
      if (end != std::string::npos) served.url = served.output.substr(at, end - at);
    }
  }
  ::close(fds[0]);
  return served;
}

TEST_F(ServerTest, ServePrintsItsUrlWarnsOffLoopbackAndStopsOnSigint) {
  for (const std::string host : {"127.0.0.1", "0.0.0.0"}) {
    auto served = start_serve({"serve", "--db", (dir_ / "index.db").string(), "--web", (dir_ / "page").string(),
                               "--port", "0", "--host", host});
    ASSERT_FALSE(served.url.empty()) << served.output;
    EXPECT_EQ(served.url.rfind("http://127.0.0.1:", 0), 0u) << served.url;
    EXPECT_EQ(served.output.find("warning") != std::string::npos, host != "127.0.0.1") << served.output;
    const int port = std::stoi(served.url.substr(std::string("http://127.0.0.1:").size()));
    httplib::Client c("127.0.0.1", port);
    auto res = c.Get("/api/info");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 200);
    ASSERT_EQ(::kill(served.pid, SIGINT), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(served.pid, &status, 0), served.pid);
    EXPECT_TRUE(WIFEXITED(status)) << status;
    EXPECT_EQ(WEXITSTATUS(status), 0);
  }
}

TEST_F(ServerTest, ServeWithoutAnIndexOrPageFolderFailsClearly) {
  const auto missing = run("serve --db " + (dir_ / "missing.db").string() + " --web " +
                           (dir_ / "page").string() + " --port 0");
  EXPECT_NE(missing.status, 0);
  EXPECT_NE(missing.err.find("missing.db"), std::string::npos) << missing.err;
  const auto no_page = run("serve --db " + (dir_ / "index.db").string() + " --web " +
                           (dir_ / "nowhere").string() + " --port 0");
  EXPECT_EQ(no_page.status, 4) << no_page.err;
  EXPECT_NE(no_page.err.find("nowhere"), std::string::npos) << no_page.err;
  const auto usage = run("serve --db " + (dir_ / "index.db").string() + " --port 70000");
  EXPECT_EQ(usage.status, 2);
}


// A second `serve` on the port of a running one used to start anyway (both bound it
// with SO_REUSEPORT and the kernel shared the connections between them): now it is
// refused, naming host and port, with the I/O exit status.
TEST_F(ServerTest, ServeRefusesAPortAnotherServeListensOn) {
  const std::string db = (dir_ / "index.db").string();
  const std::string page = (dir_ / "page").string();
  ChildProcess first(PUPPETSEARCH_CLI, {"serve", "--db", db, "--web", page, "--port", "0"});
  ASSERT_TRUE(first.wait_for_output("/\n", std::chrono::seconds(30))) << first.output();
  const std::string out = first.output();
  const auto at = out.find("http://127.0.0.1:");
  ASSERT_NE(at, std::string::npos) << out;
  const std::string port = std::to_string(std::stoi(out.substr(at + std::string("http://127.0.0.1:").size())));

  ChildProcess second(PUPPETSEARCH_CLI, {"serve", "--db", db, "--web", page, "--port", port});
  // Returns early only if it started serving (the bug); else when it exits.
  const bool served = second.wait_for_output("serving", std::chrono::seconds(30));
  const int status = second.stop(SIGTERM);
  EXPECT_FALSE(served) << second.output();
  ASSERT_TRUE(WIFEXITED(status)) << status;
  EXPECT_EQ(WEXITSTATUS(status), 4) << second.output();
  EXPECT_NE(second.output().find("port " + port + " on 127.0.0.1 is in use (another puppetsearch serve?); "
                                 "pick another with --port N"),
            std::string::npos)
      << second.output();
  // The first one still answers.
  httplib::Client c("127.0.0.1", std::stoi(port));
  auto res = c.Get("/api/info");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
}

// Any other listener on the port: the same clear refusal.
TEST_F(ServerTest, ServeRefusesAPortAnotherProgramListensOn) {
  const int sock = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(sock, 0);
  int yes = 1;
  ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  ASSERT_EQ(::bind(sock, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
  ASSERT_EQ(::listen(sock, 4), 0);
  socklen_t length = sizeof address;
  ASSERT_EQ(::getsockname(sock, reinterpret_cast<sockaddr*>(&address), &length), 0);
  const int port = ntohs(address.sin_port);
  const auto r = run("serve --db " + (dir_ / "index.db").string() + " --web " + (dir_ / "page").string() +
                     " --port " + std::to_string(port));
  ::close(sock);
  EXPECT_EQ(r.status, 4) << r.err;
  EXPECT_NE(r.err.find("port " + std::to_string(port) + " on 127.0.0.1 is in use"), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("serving"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace ps::server::test
