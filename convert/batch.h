// keyfit batch, as a library call: a dataset of clips fitted into a mirrored output tree, with a
// manifest (one JSON line a clip, appended as each ends) that makes a run resumable and a
// summary (CSV, HTML). Shards (--shard I/N) split the inputs by a stable hash of their relative
// path so that workers of a scheduler agree without talking; Merge joins their manifests.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "convert/fit.h"

namespace keyfit {

enum class BatchFormat { kKeys, kGlb, kGltf };

enum class BatchRedo {
  kResume,       // skip a clip done before with the same input, settings and version
  kRefresh,      // redo every clip
  kRetryFailed,  // redo only the clips that failed before
};

struct BatchRequest {
  std::vector<std::string> inputs;  // files and directories (recursive)
  std::string output;               // OUT_DIR
  BatchFormat format = BatchFormat::kKeys;
  std::vector<std::string> include, exclude;  // globs on the path relative to its input root
  FitRequest fit;                             // every fit option (inputs, output, html unused)
  // Per-path options: a glob on the relative path, then OPTION=VALUE (the fit option names).
  std::vector<std::pair<std::string, std::string>> per_path;
  std::string options_file;  // --options: the JSON profile the options came from ("" none)
  BatchRedo redo = BatchRedo::kResume;
  std::size_t shard = 0, shards = 1;  // --shard I/N: this worker's part
  std::size_t jobs = 0;               // clips fitted at once; 0: one per core
  bool html = false;                  // a per-clip HTML report (keyframe files)
  // Called after each clip with the clips done, failed and total so far, and the seconds left
  // (estimated; < 0 while unknown).
  std::function<void(std::size_t done, std::size_t failed, std::size_t total, double eta_s)>
      progress;
};

// One clip's line of the manifest (docs/batch.md).
struct ClipRecord {
  std::string input;  // relative to its input root, '/'-separated
  std::string root;   // the input root it was found under
  std::uint64_t size = 0;
  std::string sha256;
  std::string settings;  // the settings hash
  std::string version;   // keyfit's
  std::string status;    // ok, outside, failed, skipped
  std::string message;   // failed, outside: why
  std::string output;    // relative to OUT_DIR ("" when none was written)
  std::string output_sha256;
  std::uint64_t bytes_in = 0, bytes_out = 0;
  std::size_t frames = 0, channels = 0, keys = 0;
  std::string worst_channel;
  double worst_ratio = 0;  // the worst channel's error / tolerance
  double max_joint_angle_deg = -1, joint_angle_bound_deg = 0;
  double max_world_distance = -1, world_bound = 0;  // file units
  double max_world_distance_mm = -1;
  double seconds = 0;
};

struct BatchOutcome {
  Status status = Status::kOk;     // kUsage (nothing done), kBadInput (some clip failed), ...
  std::string message;             // the reason for kUsage, or a count
  std::vector<ClipRecord> clips;   // this run's records, in input order
  std::vector<std::string> notes;  // what resuming had to repair or decide
  std::size_t ok = 0, outside = 0, failed = 0, skipped = 0;
};

// The shard a relative path belongs to among `shards`: FNV-1a (64 bits) of its bytes, mod shards.
std::size_t ShardOf(const std::string& relative, std::size_t shards);

// Parses "I/N" (0 <= I < N); throws UsageError naming what is wrong.
void ParseShard(const std::string& text, std::size_t* shard, std::size_t* shards);

// The lowercase hex SHA-256 of `bytes`.
std::string Sha256Hex(std::string_view bytes);

// Runs the batch: finds the inputs, fits this shard's clips not done before (BatchRedo), appends
// each one's record to OUT_DIR/manifest.jsonl (manifest.I.jsonl for a shard) as it ends, and
// writes the summaries. One bad clip never stops the run. Throws UsageError before any clip for
// what cannot work (no inputs, an unreadable directory, a symlink loop, two inputs with one
// output, a shard out of range).
BatchOutcome RunBatch(const BatchRequest& request);

// Joins the shards' manifests of OUT_DIR into manifest.jsonl and the summaries, and lists the
// inputs no shard did (in BatchOutcome::notes; status kBadInput when there are any).
BatchOutcome MergeBatch(const std::string& output_dir);

// Reads a manifest: its records in order. A last line cut short (a run killed mid-write) is
// left out and said in *note; any other line that is not a record is a ParseError naming the
// line.
std::vector<ClipRecord> ReadManifest(const std::string& path, std::string* note);

}  // namespace keyfit
