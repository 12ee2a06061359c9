// The import use case: motion files -> behaviours -> index. Parallel workers read,
// pose, segment and model the files; one writer stores each finished file in its
// own transaction, in path order, so behaviour ids do not depend on scheduling.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "app/descriptions.hpp"
#include "core/error.hpp"
#include "features/feature_joints.hpp"
#include "index/index.hpp"
#include "io/read_options.hpp"
#include "retrieval/gplvm.hpp"
#include "segment/segment.hpp"

namespace ps {

struct ImportSettings {
  std::vector<std::filesystem::path> inputs;  // files or folders (searched recursively)
  std::filesystem::path db;
  std::filesystem::path descriptions;  // optional description file (app/descriptions.hpp)
  int jobs = 0;                        // worker threads, 0 = all cores
  bool rebuild = false;                // recompute everything into a new file
  double feature_fps = 30.0;           // index frame rate (new indexes only)
  SegmentSettings segmentation;
  ReadOptions read;
  const JointMapping* mapping = nullptr;
  // Train a GP-LVM (retrieval/gplvm.hpp) for every behaviour that has none trained
  // with these settings, after the files are stored, on the same number of workers.
  bool gplvm = false;
  GplvmSettings gplvm_settings;
  // Called after each batch of models is stored: done, total, seconds since the start.
  std::function<void(int, int, double)> gplvm_progress;
  // Called once when another import holds the index's lock (index/index_lock.hpp),
  // before this one waits for it.
  std::function<void()> waiting;
};

struct ImportProgress {
  int files_done = 0;
  int files_total = 0;
  std::int64_t frames_done = 0;
  double elapsed_s = 0;
  std::string current;  // the file just finished
  enum class Outcome { imported, skipped, failed } outcome = Outcome::imported;
  std::string message;  // error or summary line for that file
};

struct ImportReport {
  int files = 0;
  int imported = 0;
  int skipped = 0;
  int failed = 0;
  int behaviors = 0;     // behaviours written in this run
  int redescribed = 0;   // clips already stored whose descriptions the file changed
  std::int64_t frames = 0;
  double seconds = 0;
  int gplvm_trained = 0;     // GP-LVM models trained and stored in this run
  double gplvm_seconds = 0;  // wall time of that phase
  std::vector<Error> errors;
};

// Motion files under the inputs: .bvh, .amc, .fbx, .gltf, .glb and .dae (any case),
// sorted, duplicates removed.
// A path that does not exist is an error.
Expected<std::vector<std::filesystem::path>> find_motion_files(
    const std::vector<std::filesystem::path>& inputs);

// Per-file work that needs no database: read, segment, resample, model; one record per
// clip of the file (read_motion_clips): an FBX, glTF or Collada file with several
// animations gives one record per animation, stored as "FILE#N".
Expected<std::vector<ClipRecord>> build_clip_records(const std::filesystem::path& file,
                                                     const ImportSettings& settings, double feature_fps,
                                                     const Descriptions& descriptions);

// Content hash of a motion file (and, for AMC, its skeleton file), and of what changes
// the clip read from it: the joint mapping, the animation chosen, a BVH unit given.
Expected<std::string> motion_file_hash(const std::filesystem::path& file, const ReadOptions& read,
                                       const JointMapping* mapping = nullptr);

// Trains and stores the GP-LVM of every behaviour of `index` that has none trained
// with `settings` (all of them in a fresh index; none when nothing changed), in
// batches of one transaction each. Returns how many were trained.
Expected<int> train_missing_gplvm(Index& index, const GplvmSettings& settings, int jobs,
                                  const std::function<void(int, int, double)>& progress);

Expected<ImportReport> run_import(const ImportSettings& settings,
                                  const std::function<void(const ImportProgress&)>& progress);

}  // namespace ps
