#include "server/security.hpp"

#include <algorithm>
#include <cctype>
#include <random>

#include <fmt/format.h>

namespace ps::server {

namespace {

bool equal_nocase(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

// Compares without stopping at the first difference (the key is a secret).
bool same_secret(std::string_view a, std::string_view b) {
  if (a.size() != b.size() || a.empty()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

}  // namespace

std::vector<std::string> allowed_host_names(const std::string& bind_host) {
  std::vector<std::string> names{"localhost", "127.0.0.1", "[::1]"};
  if (!bind_host.empty() && bind_host != "0.0.0.0" && bind_host != "::" &&
      bind_host != "localhost" && bind_host != "127.0.0.1" && bind_host != "::1") {
    names.push_back(bind_host.find(':') != std::string::npos ? "[" + bind_host + "]" : bind_host);
  }
  return names;
}

bool host_header_allowed(std::string_view host, const std::vector<std::string>& names, int port) {
  // The name ends at the last ':' after any closing ']' (IPv6 literals hold colons).
  const auto bracket = host.rfind(']');
  const auto colon = host.rfind(':');
  std::string_view name = host;
  if (colon != std::string_view::npos && (bracket == std::string_view::npos || colon > bracket)) {
    name = host.substr(0, colon);
    if (host.substr(colon + 1) != std::to_string(port)) return false;
  }
  return std::any_of(names.begin(), names.end(),
                     [&](const std::string& allowed) { return equal_nocase(name, allowed); });
}

bool origin_allowed(std::string_view origin, const std::vector<std::string>& names, int port) {
  constexpr std::string_view scheme = "http://";
  if (origin.substr(0, scheme.size()) != scheme) return false;
  const auto rest = origin.substr(scheme.size());
  if (rest.empty() || rest.find('/') != std::string_view::npos) return false;
  return host_header_allowed(rest, names, port);
}

std::optional<std::filesystem::path> static_file_path(const std::filesystem::path& root,
                                                      std::string_view url_path) {
  if (url_path.empty() || url_path.front() != '/') return std::nullopt;
  std::string relative(url_path.substr(1));
  if (relative.empty()) relative = "index.html";
  for (const char c : relative) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f || c == '\\' || c == '%' || c == ':') return std::nullopt;
  }
  std::filesystem::path path = root;
  std::size_t begin = 0;
  while (begin <= relative.size()) {
    const auto end = std::min(relative.find('/', begin), relative.size());
    const std::string_view segment = std::string_view(relative).substr(begin, end - begin);
    // Also refuses "..", "." and empty segments ("a//b"), and a trailing '/'.
    if (segment.empty() || segment.front() == '.') return std::nullopt;
    path /= std::string(segment);
    begin = end + 1;
  }
  // Symlinks: the resolved file must still lie in the (canonical) root.
  std::error_code ec;
  const auto resolved = std::filesystem::weakly_canonical(path, ec);
  if (ec) return std::nullopt;
  auto r = root.begin();
  auto p = resolved.begin();
  for (; r != root.end(); ++r, ++p) {
    if (p == resolved.end() || *r != *p) return std::nullopt;
  }
  return resolved;
}

std::string make_token() {
  std::random_device device;
  std::string token;
  for (int i = 0; i < 4; ++i) token += fmt::format("{:08x}", device());
  return token;
}

bool is_loopback_address(std::string_view address) {
  if (address == "localhost" || address == "::1" || address == "[::1]") return true;
  constexpr std::string_view mapped = "::ffff:";
  if (address.substr(0, mapped.size()) == mapped) address.remove_prefix(mapped.size());
  return address.substr(0, 4) == "127.";
}

Access remote_access(std::string_view peer_address, bool beyond_loopback, std::string_view cookie_header,
                     std::string_view query_key, std::string_view key) {
  if (!beyond_loopback || is_loopback_address(peer_address)) return Access::allowed;
  // Cookie: a=1; ps_key=...; b=2
  std::size_t begin = 0;
  while (begin < cookie_header.size()) {
    auto end = cookie_header.find(';', begin);
    if (end == std::string_view::npos) end = cookie_header.size();
    auto pair = cookie_header.substr(begin, end - begin);
    while (!pair.empty() && pair.front() == ' ') pair.remove_prefix(1);
    const auto eq = pair.find('=');
    if (eq != std::string_view::npos && pair.substr(0, eq) == kKeyCookie && same_secret(pair.substr(eq + 1), key)) {
      return Access::allowed;
    }
    begin = end + 1;
  }
  return same_secret(query_key, key) ? Access::key_given : Access::refused;
}

std::string key_cookie(std::string_view key) {
  return fmt::format("{}={}; HttpOnly; SameSite=Strict; Path=/", kKeyCookie, key);
}

}  // namespace ps::server
