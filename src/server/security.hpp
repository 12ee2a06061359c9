// The web server's request checks, as pure functions so that tests can reach every
// case: the Host header (DNS rebinding), the Origin of state-changing requests
// (cross-site requests), and the mapping of a URL path onto the static folder
// (traversal by "..", encoded dots and backslashes, NUL bytes, symlinks).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ps::server {

// The host names the server answers to: localhost, 127.0.0.1 and [::1], plus the
// address it is bound to when that is a specific one (not 0.0.0.0 or ::).
std::vector<std::string> allowed_host_names(const std::string& bind_host);

// A Host header is the server's own when it is one of `names`, case-insensitively,
// with no port or with exactly `port`.
bool host_header_allowed(std::string_view host, const std::vector<std::string>& names, int port);

// An Origin header is same-origin when it is "http://" + an allowed Host value.
bool origin_allowed(std::string_view origin, const std::vector<std::string>& names, int port);

// The file under `root` (a canonical folder) that a decoded URL path names, or
// nothing when the path is not a plain relative one: NUL or control bytes,
// backslashes, a '%' left over (double encoding), empty, "." or ".." segments,
// hidden names, or a symlink that resolves outside the folder. "/" names
// index.html. The file need not exist.
std::optional<std::filesystem::path> static_file_path(const std::filesystem::path& root,
                                                      std::string_view url_path);

// A fresh random token, 32 hex digits (also the access key of a non-loopback server).
std::string make_token();

// An address (numeric, as the peer's) on the loopback interface: 127.0.0.0/8, ::1,
// or ::ffff:127.x.x.x. A bind host of a name other than "localhost" counts as not.
bool is_loopback_address(std::string_view address);

// Listening beyond loopback, a client on another machine must present the access key
// (which it cannot read from the page): once as "?key=KEY" in a URL, which answers
// with an HttpOnly cookie, afterwards as that cookie. Loopback peers need no key.
constexpr const char* kKeyCookie = "ps_key";
enum class Access { allowed, key_given, refused };
Access remote_access(std::string_view peer_address, bool beyond_loopback, std::string_view cookie_header,
                     std::string_view query_key, std::string_view key);
// The Set-Cookie value that key_given answers with.
std::string key_cookie(std::string_view key);

}  // namespace ps::server
