// Exact collision checks with FCL: oriented boxes (yaw only) as fcl::Boxd.
#pragma once

#include <string>
#include <vector>

#include "core/box.h"

namespace occloop {

/// True when the two boxes overlap or touch (FCL collide on OBBs).
bool BoxesCollide(const Box& a, const Box& b);

/// Signed planar distance between two footprints (FCL distance; 0 when they overlap).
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

  void Set(std::vector<Obstacle> obstacles);
  const std::vector<Obstacle>& obstacles() const;
  /// Indices (into obstacles()) of every obstacle the box collides with, ascending.
  std::vector<int> Colliding(const Box& query) const;
  bool AnyCollision(const Box& query) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace occloop
