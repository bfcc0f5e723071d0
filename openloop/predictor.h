// What is scored: a SamplePredictor turns one evaluation sample into a
// prediction (occupancy at t, t+1 s, t+2 s, t+3 s on the Occ3D grid, [x][y][z],
// 17 = free; six 0.5 s waypoints in the ego frame at t). Each part may be
// absent, with the reason; the scorer leaves the sample out of the metrics
// that need the missing part and counts why.
//
// Predictor specs (MakePredictorFactory):
//   "oracle"                    ground truth as the prediction: the Occ3D
//                               labels of keyframes t, t+2, t+4, t+6 and the
//                               ego_pose trajectory. Evaluation-side only (it
//                               reads the ground truth of the sample being
//                               scored, which model/ may never do); the
//                               reference row of the tables (mIoU 100, L2 0).
//   "oracle:NXxNYxNZ"           the same labels pooled onto an NX x NY x NZ
//                               grid over the Occ3D range (PoolLabels, a cell
//                               occupied when at least 25 % of its voxels
//                               are) and upsampled back: the ceiling of any
//                               model predicting on that grid (100x100x16 for
//                               `small`).
//   anything else               a model spec (model/registry.h): "preworld:CKPT",
//                               "preworld-untrained:CONFIG", "torchscript:PATH",
//                               "copy-paste:<inner>".
// and, for `occloop score`, MakeDumpPredictorFactory(DIR), which reads the
// prediction folder format below.
//
// The prediction folder format: openloop/prediction.h.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/trajectory.h"
#include "openloop/dataset.h"
#include "openloop/prediction.h"

namespace occloop::openloop {

/// One per worker thread (a model instance is not shared between threads).
class SamplePredictor {
 public:
  virtual ~SamplePredictor() = default;
  /// Fills *out. A whole-sample failure (an image that will not decode, a
  /// model error) is a SkipReason in *failure and leaves *out empty.
  virtual void Predict(const OpenLoopDataset& data, size_t sample, const SampleGroundTruth& gt, SamplePrediction* out,
                       std::optional<SkipReason>* failure) = 0;
};

/// Makes one predictor per worker. Called from the worker threads.
using PredictorFactory = std::function<std::unique_ptr<SamplePredictor>()>;

/// The spec -> predictor table above. The returned factory loads the model
/// when called. @throws InputError for an unknown or unloadable spec (checked
/// once here by loading the model).
PredictorFactory MakePredictorFactory(const std::string& spec);

/// Reads predictions from a folder in the format above. Missing or malformed
/// files are SkipReasons naming the file and key, never exceptions.
PredictorFactory MakeDumpPredictorFactory(const std::string& dir);

}  // namespace occloop::openloop
