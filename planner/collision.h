// Exact collision checks with FCL: oriented boxes (yaw only) as fcl::Boxd.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/box.h"

namespace occloop {

/// Boxes closer than this count as touching (and so as colliding).
constexpr double kTouchTolerance_m = 1e-9;

/// True when the two boxes overlap or touch (FCL collide on the 3D OBBs, then
/// FCL distance <= kTouchTolerance_m). Boxes in the same frame; z matters.
/// @throws std::invalid_argument for a non-finite box or a size <= 0 (message
///   carries Box::DebugString()).
bool BoxesCollide(const Box& a, const Box& b);

/// Planar distance between the two footprints (FCL distance on the yaw-rotated
/// rectangles, z ignored); 0 when the footprints overlap or touch, never negative.
/// @throws std::invalid_argument as BoxesCollide.
double BoxDistance(const Box& a, const Box& b);

/// One obstacle in a collision world.
struct Obstacle {
  std::string id;
  Box box;
  int tag = 0;  ///< caller's label (e.g. Occ3D class id)
};

/// Many obstacles, one query box: a broad phase (FCL dynamic AABB tree) over
/// the obstacles, then exact narrow phase. Build once per step, query many times.
class CollisionWorld {
 public:
  CollisionWorld();
  ~CollisionWorld();
  CollisionWorld(CollisionWorld&&) noexcept;
  CollisionWorld& operator=(CollisionWorld&&) noexcept;
  CollisionWorld(const CollisionWorld&) = delete;
  CollisionWorld& operator=(const CollisionWorld&) = delete;

  /// Replaces the obstacles and rebuilds the broad phase.
  /// @throws std::invalid_argument for an invalid obstacle box (names its id).
  void Set(std::vector<Obstacle> obstacles);
  const std::vector<Obstacle>& obstacles() const;
  /// Indices (into obstacles()) of every obstacle the box collides with
  /// (BoxesCollide semantics, touching included), ascending.
  /// @throws std::invalid_argument for an invalid query.
  std::vector<int> Colliding(const Box& query) const;
  bool AnyCollision(const Box& query) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace occloop
