// The behaviour index: one SQLite file holding clips, their behaviours, each
// behaviour's feature matrix at the index frame rate, and what retrieval precomputes
// per behaviour (PCA model, joint velocity histogram). See docs/index.md for the
// schema.
//
// WAL mode with a busy timeout, so readers work while an import writes; the schema
// version lives in PRAGMA user_version. Each clip is written in one transaction, so a
// crash leaves every clip either whole or absent. Every value read is checked
// (index_rows.hpp, with the rows' checksums); anything amiss is bad input naming
// where. Imports take turns through index_lock.hpp.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "features/body_features.hpp"
#include "index/sqlite.hpp"
#include "math/pca.hpp"
#include "retrieval/gplvm.hpp"

namespace ps {

constexpr int kIndexSchemaVersion = 3;  // 2 added behavior_gplvm, 3 the checksums
constexpr int kPcaComponentsStored = 10;

struct ClipEntry {
  std::int64_t id = 0;
  std::string path;          // absolute source path
  std::string content_hash;  // of the file (and its ASF skeleton)
  std::string format;        // "bvh", "asf/amc"
  double fps = 0;            // the source's frame rate
  int frames = 0;            // source frames
  std::string skeleton;      // skeleton name
  std::string subject;       // e.g. "14" for CMU's 14_06
  std::string description;
};

struct BehaviorEntry {
  std::int64_t id = 0;
  std::int64_t clip_id = 0;
  std::string clip;   // source path
  int start_frame = 0;  // source frames, end exclusive
  int end_frame = 0;
  double fps = 0;       // the source's frame rate
  std::string description;
  double duration_s() const { return fps > 0 ? (end_frame - start_frame) / fps : 0.0; }
  std::int64_t skeleton_id = 0;  // its clip's skeleton (SkeletonEntry::id)
  std::string trial_description;  // its clip's (equal to description unless labelled apart)
};

// A skeleton some behaviours use.
struct SkeletonEntry {
  std::int64_t id = 0;
  std::string name;
  std::string definition;  // the runtime skeleton as JSON (ClipRecord::skeleton_json)
  int behaviors = 0;       // how many behaviours' clips use it
};

// One behaviour as retrieval needs it.
struct BehaviorData {
  int start_frame = 0;
  int end_frame = 0;
  FeatureMatrix features;  // index frames x 42, at the index frame rate
  PcaModel pca;            // up to kPcaComponentsStored components
  Eigen::VectorXf velocity_histogram;  // 42
  std::string description;  // its own, where labels cover it; empty: its clip's
};

// A whole clip to store.
struct ClipRecord {
  ClipEntry clip;
  std::string skeleton_json;  // the runtime skeleton (names, parents, offsets)
  // What finds the skeleton's row when it is not skeleton_json (empty): the skeleton
  // without the torso pose measured from this clip, so that the same rig's clips
  // share a row (and the first one's torso pose).
  std::string skeleton_key;
  std::vector<BehaviorData> behaviors;
};

struct IndexStats {
  int clips = 0;
  int behaviors = 0;
  double seconds = 0;
  std::int64_t feature_bytes = 0;
  std::int64_t file_bytes = 0;
};

class Index {
 public:
  // writable creates the file with the current schema if it does not exist, and
  // migrates an older version. A file that is not an index, one from a newer schema
  // version, one lacking a table or column, or (to a reader) one from an older version
  // is an error. Readers never write: in a folder that cannot be written they open the
  // file immutable (open_immutable) when it has no -wal, so no -shm is needed.
  static Expected<Index> open(const std::filesystem::path& path, bool writable);
  // Read-only without locks or -shm/-wal files (SQLite's immutable=1): only for a file
  // nothing writes while it is open.
  static Expected<Index> open_immutable(const std::filesystem::path& path);

  double feature_fps() const { return feature_fps_; }
  const std::filesystem::path& path() const { return db_.path(); }

  // meta.content_token: a random value renewed in the same transaction as every change
  // of clips, behaviours, GP-LVM models or the query skeleton, so that a precomputed
  // query file (app/query_file.hpp) can tell cheaply whether it was built from this
  // content. None in an index no import of this version has written yet.
  Expected<std::optional<std::string>> content_token() const;
  // Writes one when there is none (import does, so that an unchanged index gets one).
  Status ensure_content_token();

  // The stored content hash of a clip by source path, if it is in the index.
  Expected<std::optional<std::string>> clip_hash(const std::string& path) const;
  // Replaces any clip with the same path, in one transaction. Returns the clip id.
  Expected<std::int64_t> put_clip(const ClipRecord& record);
  Status remove_clip(const std::string& path);

  // New descriptions for stored clips and behaviours (import --descriptions of files
  // already imported), in one transaction. Descriptions are not in the query file, so
  // the content token stays.
  struct DescriptionChange {
    std::int64_t clip_id = 0;
    std::string clip;
    std::vector<std::pair<std::int64_t, std::string>> behaviors;  // behaviour id, description
  };
  Status set_descriptions(const std::vector<DescriptionChange>& changes);

  Expected<std::vector<ClipEntry>> clips() const;
  Expected<std::vector<BehaviorEntry>> behaviors() const;
  Expected<BehaviorData> behavior_data(std::int64_t behavior_id) const;
  Expected<IndexStats> stats() const;

  // GP-LVM models (behavior_gplvm). gplvm_models: behaviour id -> model trained with
  // `settings_key`, or with any settings when it is empty (none for a version 1 file,
  // which has no such table). Models of a
  // behaviour go when the behaviour goes (a changed clip is re-imported whole).
  Expected<std::unordered_map<std::int64_t, GplvmParams>> gplvm_models(const std::string& settings_key) const;
  // Behaviours with no model trained with `settings_key`, in id order.
  Expected<std::vector<std::int64_t>> behaviors_without_gplvm(const std::string& settings_key) const;
  // Stores (replacing) models in one transaction.
  Status put_gplvm(const std::vector<std::pair<std::int64_t, GplvmParams>>& models,
                   const std::string& settings_key);

  // The skeleton puppet queries are retargeted to: the one set with
  // set_query_skeleton, else that of the most common subject's clips.
  Expected<std::optional<std::string>> query_skeleton_json() const;
  Status set_query_skeleton(const std::string& skeleton_name);
  // Every skeleton used by at least one behaviour, in id order.
  Expected<std::vector<SkeletonEntry>> skeletons() const;

  Status close() { return db_.close(); }
  const sql::Database& database() const { return db_; }

 private:
  static Expected<Index> finish_open(sql::Database db, bool writable);
  sql::Database db_;
  double feature_fps_ = 30.0;
};

// The settings_key of GP-LVM models trained with `settings`.
std::string gplvm_settings_key(const GplvmSettings& settings);

// Creates a new empty index (feature rate fixed for its lifetime) at `path`,
// failing if the file exists.
Expected<Index> create_index(const std::filesystem::path& path, double feature_fps);

}  // namespace ps
