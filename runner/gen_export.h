// `occloop gen`: every entry of a suite driven by the expert (SUMO drives the
// ego), exported as a nuScenes/Occ3D tree at the 2 Hz keyframes: the six
// camera views (RGB, depth, class id), Occ3D labels with masks, ego poses, the
// agents and props of the world state as annotations, and the devkit's map
// mask. The format (layout, frames, tokens, what num_lidar_pts and
// visibility_token hold) is datasets/nuscenes_export.h.
//
// Scenes run in forked worker processes (libsumo allows one simulation per
// process); call ExportDataset before this process starts SUMO or OpenGL, whose
// state does not survive a fork. Each
// finished scene leaves its tables under OUT/.parts/<scene>/tables/ with a
// `done` marker (its keyframe count), so a killed export resumes where it
// stopped; the parts are merged in suite order at the end, so the bytes do not
// depend on the number of workers.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "scenarios/scenario.h"

namespace occloop {

struct GenExportOptions {
  std::string suite_file;
  std::string out_dir;             ///< the dataset root
  std::string cache_dir;           ///< generated networks; empty: out_dir/.cache
  int width = 1600, height = 900;  ///< camera resolution in pixels
  int jobs = 1;                    ///< worker processes
  double max_duration_s = 0.0;     ///< caps each episode; 0: the scenario's duration

  /// @throws std::invalid_argument naming the field: empty suite_file or
  ///   out_dir, a non-positive size or jobs, a negative max_duration_s.
  void Validate() const;
  /// cache_dir, or out_dir/.cache when empty.
  std::string CacheDir() const;
};

/// The scenes of an export and which of them an earlier call finished.
struct GenExportPlan {
  Suite suite;
  std::vector<size_t> pending;  ///< suite indices without a `done` part, ascending
  size_t done_before = 0;    ///< entries already done
};

/// Validates the options, loads the suite, creates out_dir and finds the
/// finished parts. @throws InputError for a bad suite file.
GenExportPlan PlanGenExport(const GenExportOptions& options);

/// One generated scene, as reported by the worker process that ran it.
struct GenSceneReport {
  size_t entry_index = 0;    ///< in the suite
  size_t entries = 0;        ///< suite size
  std::string run_id;        ///< the scene name
  bool ok = false;
  std::string error;         ///< what() of the failure, when !ok
  size_t keyframes = 0;      ///< when ok
  double wall_s = 0.0;
};

struct GenExportResult {
  size_t entries = 0;          ///< suite size
  size_t failed = 0;           ///< entries still without a `done` part
  size_t workers_failed = 0;   ///< workers that exited non-zero or by a signal
  /// Filled when every scene is done and the tables were written:
  std::string version;         ///< "v1.0-<suite name>", under out_dir
  size_t scenes = 0, keyframes = 0, annotations = 0;
  size_t new_keyframes = 0;    ///< keyframes of the scenes of plan.pending
  bool complete() const { return failed == 0; }
};

/// Generates plan.pending in min(jobs, pending) forked workers (entry n of pending goes
/// to worker n % workers), calling on_scene (optional) in the worker after
/// each scene. A failing scene is reported and leaves no `done` marker; the
/// others go on. When every entry is done, the parts are merged and written
/// as out_dir/v1.0-<suite>/; otherwise nothing is merged (rerun to retry).
/// @throws std::runtime_error when fork fails.
GenExportResult ExportDataset(const GenExportOptions& options, const GenExportPlan& plan,
                              const std::function<void(const GenSceneReport&)>& on_scene = {});

/// Drives one suite entry with the expert in this process and writes its
/// images, labels, map mask and part tables (OUT/.parts/<run id>/); entry_index
/// places its timestamps (datasets/nuscenes_export.h ExportSceneStart_us).
/// Returns the number of keyframes.
/// @throws InputError / SimError from the scenario and the simulation,
///   std::runtime_error when the drive produced no keyframe or a file cannot
///   be written.
size_t GenerateScene(const GenExportOptions& options, const SuiteEntry& entry, size_t entry_index);

}  // namespace occloop
