// The server's shared state and the pieces its request handlers share (internal to
// the web module).
#pragma once

#include <array>
#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/query.hpp"
#include "features/body_features.hpp"
#include "index/index.hpp"
#include "puppet/retarget.hpp"
#include "server/connections.hpp"
#include "server/live.hpp"
#include "server/server.hpp"

// After Eigen: <resolv.h>, which it pulls in, defines a macro `_res`.
#include <httplib.h>

namespace ps::server {

// Puppet poses to the 14 feature joints' positions (body-centred, metres) on the
// index's query skeleton (the query state load_index built): what the page draws.
class PoseToJoints {
 public:
  static Expected<PoseToJoints> create(std::shared_ptr<const QuerySkeleton> skeleton);
  std::array<float, kFeatureDims> joints(const PuppetPose& pose) const;
  Expected<FeatureMatrix> take_joints(const Take& take, double fps) const;

 private:
  std::shared_ptr<const QuerySkeleton> skeleton_;
};

struct WebServer::State {
  ServeOptions options;
  std::filesystem::path static_root;  // canonical
  std::vector<std::string> host_names;
  bool beyond_loopback = false;  // clients of other machines need the access key
  GuardedServer http;
  int port = 0;
  std::atomic<std::size_t> streams{0};  // open GET /api/live/stream answers

  std::mutex query_mutex;  // queries, one at a time (they use the loaded models)
  std::atomic<std::size_t> queries{0};  // running or waiting for query_mutex

  // The index as loaded; replaced whole when the file changes (reload.cpp), while
  // requests under way keep the copy they started with.
  struct Loaded {
    Loaded(Index i, LoadedIndex l, PoseToJoints p) : index(std::move(i)), loaded(std::move(l)), poser(std::move(p)) {}
    Index index;
    LoadedIndex loaded;
    PoseToJoints poser;
    double loaded_at = 0;    // Unix seconds
    std::mutex index_mutex;  // the SQLite handle and the preview cache
    std::map<std::int64_t, std::shared_ptr<const std::string>> previews;  // behaviour id -> joints JSON
  };
  std::shared_ptr<Loaded> current() const {
    std::lock_guard lock(loaded_mutex);
    return loaded;
  }
  mutable std::mutex loaded_mutex;
  std::shared_ptr<Loaded> loaded;
  // What reload.cpp watches: the file as loaded, and the last look at it.
  struct FileStamp {
    unsigned long long inode = 0, size = 0;
    long long mtime_ns = 0;
    bool operator==(const FileStamp&) const = default;
  };
  FileStamp stamp;
  double last_check = 0;  // steady seconds
  std::string reload_error;  // the last failed reload's, empty after a good one (loaded_mutex)
  std::mutex reload_mutex;   // one reload at a time; guards stamp and last_check

  LiveHub hub;
  TakePlayer player{hub};
  std::unique_ptr<DeviceSession> device;  // attach_device's; null without a puppet
  std::string device_port;

  explicit State(ServeOptions o) : options(std::move(o)), http(options.limits) {}
  // Loads the index at options.db (used at start and by reloads).
  static Expected<std::shared_ptr<Loaded>> load(const std::filesystem::path& db);
  // Before a request: at most once a second, looks whether the index file was
  // replaced (e.g. by `import --rebuild`) and loads it; a failed load keeps the old.
  void maybe_reload();
};

// The handlers of docs/api.md, registered on state.http.
void register_api(WebServer::State& state);

// An error answer: {"error": message} with the HTTP status of its kind.
void send_error(httplib::Response& response, const Error& error);
void send_error(httplib::Response& response, int status, const std::string& message);
void send_json(httplib::Response& response, const nlohmann::json& body);

// frames x 42 joint positions as the API's {"fps", "joints", "bones", "frames"}
// (millimetre precision), written directly: previews are large and asked for often.
std::string joints_json(const FeatureMatrix& positions, double fps);

}  // namespace ps::server
