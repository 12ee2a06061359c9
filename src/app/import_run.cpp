// run_import: the worker pool and the ordered writer.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <set>
#include <thread>
#include <unordered_map>
#include <variant>

#include <unistd.h>

#include "app/import.hpp"
#include "index/index_lock.hpp"
#include "io/assimp_reader.hpp"

namespace ps {

namespace {

struct Skipped {};
// A file's records: one per clip (several for a file with several animations).
using Outcome = std::variant<std::monostate, Skipped, std::vector<ClipRecord>, Error>;

// Slots filled by workers in any order and drained by the writer in file order.
class OrderedResults {
 public:
  explicit OrderedResults(std::size_t count) : slots_(count), ready_(count, 0) {}
  void put(std::size_t i, Outcome outcome) {
    {
      std::lock_guard lock(mutex_);
      slots_[i] = std::move(outcome);
      ready_[i] = 1;
    }
    changed_.notify_all();
  }
  Outcome take(std::size_t i) {
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [&] { return ready_[i] != 0; });
    return std::move(slots_[i]);
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<Outcome> slots_;
  std::vector<char> ready_;
};

void remove_quietly(const std::filesystem::path& path) {
  std::error_code ec;
  std::filesystem::remove(path, ec);
}

std::filesystem::path with_suffix(const std::filesystem::path& path, const std::string& suffix) {
  auto out = path;
  out += suffix;
  return out;
}

// Clips already in the index (skipped as unchanged, or imported before the file gave
// them labels) take the descriptions the file gives now. Returns how many changed.
Expected<int> redescribe_stored(Index& index, const Descriptions& descriptions) {
  auto clips = index.clips();
  if (!clips) return clips.take_error();
  auto behaviors = index.behaviors();
  if (!behaviors) return behaviors.take_error();
  std::unordered_map<std::int64_t, std::vector<const BehaviorEntry*>> by_clip;
  for (const BehaviorEntry& b : *behaviors) by_clip[b.clip_id].push_back(&b);
  std::vector<Index::DescriptionChange> changes;
  for (const ClipEntry& clip : *clips) {
    const auto& own = by_clip[clip.id];
    std::vector<std::pair<double, double>> spans;
    for (const BehaviorEntry* b : own) spans.emplace_back(b->start_frame / b->fps, b->end_frame / b->fps);
    const ClipDescription described = describe_clip(descriptions, clip.path, spans);
    if (!described.found) continue;
    bool same = described.clip == clip.description;
    for (std::size_t i = 0; same && i < own.size(); ++i) same = described.behaviors[i] == own[i]->description;
    if (same) continue;
    Index::DescriptionChange change{clip.id, described.clip, {}};
    for (std::size_t i = 0; i < own.size(); ++i) change.behaviors.emplace_back(own[i]->id, described.behaviors[i]);
    changes.push_back(std::move(change));
  }
  if (auto stored = index.set_descriptions(changes); !stored) return stored.error();
  return static_cast<int>(changes.size());
}

}  // namespace

Expected<ImportReport> run_import(const ImportSettings& settings,
                                  const std::function<void(const ImportProgress&)>& progress) {
  const auto started = std::chrono::steady_clock::now();
  auto files = find_motion_files(settings.inputs);
  if (!files) return files.take_error();
  Descriptions descriptions;
  if (!settings.descriptions.empty()) {
    auto read = read_descriptions(settings.descriptions);
    if (!read) return read.take_error();
    descriptions = std::move(*read);
  }
  if (auto valid = settings.segmentation.validate(); !valid) return valid.take_error();
  // Held until the end, across the rebuild's rename: one import of an index at a time.
  auto lock = IndexLock::acquire(settings.db, settings.waiting);
  if (!lock) return lock.take_error();

  // --rebuild writes a fresh file beside the old one and renames it over only when
  // complete; otherwise the existing index is updated in place, clip by clip.
  const std::filesystem::path target = settings.rebuild
                                           ? with_suffix(settings.db, fmt::format(".rebuild-{}", ::getpid()))
                                           : settings.db;
  std::error_code ec;
  Expected<Index> opened = Error{};
  if (settings.rebuild || !std::filesystem::exists(target, ec)) {
    opened = create_index(target, settings.feature_fps);
  } else {
    opened = Index::open(target, true);
  }
  if (!opened) return opened.take_error();
  Index index = std::move(*opened);
  const double feature_fps = index.feature_fps();

  std::unordered_map<std::string, std::string> known;
  // Stored "FILE#N" clips by FILE: a file's animations are checked and replaced together.
  std::unordered_map<std::string, std::vector<std::string>> addressed;
  if (!settings.rebuild) {
    auto clips = index.clips();
    if (!clips) return clips.take_error();
    for (auto& clip : *clips) {
      const AnimationAddress address = split_animation_address(clip.path);
      if (address.animation) addressed[address.file.string()].push_back(clip.path);
      known.emplace(std::move(clip.path), std::move(clip.content_hash));
    }
  }
  const auto stored_hash = [&](const std::string& file) -> const std::string* {
    if (const auto it = known.find(file); it != known.end()) return &it->second;
    if (const auto it = addressed.find(file); it != addressed.end()) return &known.at(it->second.front());
    return nullptr;
  };

  const std::size_t count = files->size();
  OrderedResults results(count);
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  auto worker = [&] {
    for (std::size_t i; !stop && (i = next.fetch_add(1)) < count;) {
      const auto& file = (*files)[i];
      if (const std::string* stored = stored_hash(file.string())) {
        auto hash = motion_file_hash(file, settings.read, settings.mapping);
        if (hash && *hash == *stored) {
          results.put(i, Skipped{});
          continue;
        }
      }
      auto records = build_clip_records(file, settings, feature_fps, descriptions);
      results.put(i, records ? Outcome(std::move(*records)) : Outcome(records.take_error()));
    }
  };
  const int jobs = settings.jobs > 0 ? settings.jobs
                                     : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  std::vector<std::thread> workers;
  for (int j = 0; j < std::min<int>(jobs, static_cast<int>(std::max<std::size_t>(count, 1))); ++j) {
    workers.emplace_back(worker);
  }

  ImportReport report;
  report.files = static_cast<int>(count);
  std::optional<Error> fatal;
  for (std::size_t i = 0; i < count && !fatal; ++i) {
    Outcome outcome = results.take(i);
    ImportProgress step;
    step.current = (*files)[i].string();
    if (std::holds_alternative<Skipped>(outcome)) {
      ++report.skipped;
      step.outcome = ImportProgress::Outcome::skipped;
      step.message = "unchanged";
    } else if (auto* error = std::get_if<Error>(&outcome)) {
      ++report.failed;
      if (error->file.empty()) error->file = step.current;
      step.outcome = ImportProgress::Outcome::failed;
      step.message = error->describe();
      report.errors.push_back(*error);
    } else if (auto* records = std::get_if<std::vector<ClipRecord>>(&outcome)) {
      std::set<std::string> paths;
      int behaviors = 0;
      int frames = 0;
      for (const ClipRecord& record : *records) {
        const auto written = index.put_clip(record);
        if (!written) {
          // The index itself failed (full disk, read-only folder): stop, keep what is
          // committed.
          fatal = written.error();
          break;
        }
        paths.insert(record.clip.path);
        behaviors += static_cast<int>(record.behaviors.size());
        frames += record.clip.frames;
      }
      if (fatal) break;
      // The file's clips stored before under other paths (it had other animations).
      std::vector<std::string> stale;
      if (const auto it = addressed.find(step.current); it != addressed.end()) stale = it->second;
      if (known.count(step.current) != 0) stale.push_back(step.current);
      for (const std::string& path : stale) {
        if (paths.count(path) != 0) continue;
        if (auto removed = index.remove_clip(path); !removed) {
          fatal = removed.error();
          break;
        }
      }
      if (fatal) break;
      ++report.imported;
      report.behaviors += behaviors;
      report.frames += frames;
      step.outcome = ImportProgress::Outcome::imported;
      step.message = records->size() == 1
                         ? fmt::format("{} frames, {} behaviours", frames, behaviors)
                         : fmt::format("{} animations, {} frames, {} behaviours", records->size(), frames,
                                       behaviors);
    }
    step.files_done = static_cast<int>(i + 1);
    step.files_total = static_cast<int>(count);
    step.frames_done = report.frames;
    step.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (progress) progress(step);
  }
  stop = true;
  for (auto& thread : workers) thread.join();
  if (!fatal && !descriptions.empty()) {
    auto redescribed = redescribe_stored(index, descriptions);
    if (!redescribed) fatal = redescribed.error();
    else report.redescribed = *redescribed;
  }
  if (!fatal && settings.gplvm) {
    const auto phase = std::chrono::steady_clock::now();
    auto trained = train_missing_gplvm(index, settings.gplvm_settings, jobs, settings.gplvm_progress);
    if (!trained) {
      fatal = trained.error();
    } else {
      report.gplvm_trained = *trained;
      report.gplvm_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - phase).count();
    }
  }
  const auto closed = index.close();
  if (fatal || !closed) {
    if (settings.rebuild) {
      remove_quietly(target);
      remove_quietly(with_suffix(target, "-wal"));
      remove_quietly(with_suffix(target, "-shm"));
    }
    return fatal ? *fatal : closed.error();
  }
  if (settings.rebuild) {
    remove_quietly(with_suffix(settings.db, "-wal"));
    remove_quietly(with_suffix(settings.db, "-shm"));
    std::filesystem::rename(target, settings.db, ec);
    if (ec) {
      remove_quietly(target);
      return file_error(ErrorKind::io, settings.db.string(), "cannot replace the index: {}", ec.message());
    }
  }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return report;
}

}  // namespace ps
