// The index reloaded when its file is replaced (`import --rebuild` and imports write
// a new file and rename it over the old: the inode changes), so that a running server
// answers from what the file holds, and says when it could not.
#include <sys/stat.h>

#include <chrono>
#include <cstdio>

#include "server/state.hpp"

namespace ps::server {

Expected<std::shared_ptr<WebServer::State::Loaded>> WebServer::State::load(const std::filesystem::path& db) {
  auto index = Index::open(db, false);
  if (!index) return index.take_error();
  auto loaded = load_index(*index, RetrievalSettings{});
  if (!loaded) return loaded.take_error();
  auto poser = PoseToJoints::create(loaded->query_skeleton);
  if (!poser) return poser.take_error();
  auto out = std::make_shared<Loaded>(std::move(*index), std::move(*loaded), std::move(*poser));
  out->loaded_at = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  return out;
}

void WebServer::State::maybe_reload() {
  std::unique_lock lock(reload_mutex, std::try_to_lock);
  if (!lock) return;  // another request is looking (or loading): this one uses the old
  const double now = host_now_s();
  if (last_check != 0 && now - last_check < 1.0) return;
  last_check = now;
  struct stat st {};
  if (::stat(options.db.c_str(), &st) != 0) return;  // gone for now: keep serving what we have
  const FileStamp seen{static_cast<unsigned long long>(st.st_ino), static_cast<unsigned long long>(st.st_size),
                       static_cast<long long>(st.st_mtim.tv_sec) * 1000000000LL + st.st_mtim.tv_nsec};
  if (stamp == FileStamp{}) stamp = seen;  // the first look: the file about to be loaded
  if (seen == stamp) return;
  stamp = seen;
  auto fresh = load(options.db);
  std::lock_guard swap(loaded_mutex);
  if (!fresh) {
    reload_error = fresh.error().describe();
    std::fprintf(stderr, "puppetsearch: the index changed but could not be loaded (still serving the old one): %s\n",
                 reload_error.c_str());
    return;
  }
  reload_error.clear();
  loaded = std::move(*fresh);
  std::fprintf(stderr, "puppetsearch: reloaded %s (%zu behaviours)\n", options.db.string().c_str(),
               loaded->loaded.behaviors.size());
}

}  // namespace ps::server
