#include "planner/collision.h"

#include <fcl/fcl.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace occloop {
namespace {

void ValidateBox(const Box& b, const char* what) {
  const bool finite = b.center.allFinite() && std::isfinite(b.yaw) && std::isfinite(b.length) &&
                      std::isfinite(b.width) && std::isfinite(b.height);
  if (!finite || b.length <= 0.0 || b.width <= 0.0 || b.height <= 0.0) {
    throw std::invalid_argument(std::string(what) + " must be finite with positive sizes, got " + b.DebugString());
  }
}

fcl::Transform3d BoxTransform(const Box& b, double z_center) {
  fcl::Transform3d X = fcl::Transform3d::Identity();
  X.linear() = RotZ(b.yaw);
  X.translation() = fcl::Vector3d(b.center.x(), b.center.y(), z_center);
  return X;
}

// Footprint distance: both boxes share the same z slab so FCL measures in the plane.
constexpr double kPlanarSlabHeight_m = 1.0;

}  // namespace

bool BoxesCollide(const Box& a, const Box& b) {
  ValidateBox(a, "BoxesCollide: box a");
  ValidateBox(b, "BoxesCollide: box b");
  auto ga = std::make_shared<fcl::Boxd>(a.length, a.width, a.height);
  auto gb = std::make_shared<fcl::Boxd>(b.length, b.width, b.height);
  fcl::CollisionObjectd oa(ga, BoxTransform(a, a.center.z()));
  fcl::CollisionObjectd ob(gb, BoxTransform(b, b.center.z()));
  fcl::CollisionRequestd req;
  fcl::CollisionResultd res;
  fcl::collide(&oa, &ob, req, res);
  if (res.isCollision()) return true;
  // Touching counts as a collision (within kTouchTolerance_m).
  fcl::DistanceRequestd dreq;
  dreq.gjk_solver_type = fcl::GST_INDEP;
  fcl::DistanceResultd dres;
  const double d = fcl::distance(&oa, &ob, dreq, dres);
  return d <= kTouchTolerance_m;
}

double BoxDistance(const Box& a, const Box& b) {
  ValidateBox(a, "BoxDistance: box a");
  ValidateBox(b, "BoxDistance: box b");
  auto ga = std::make_shared<fcl::Boxd>(a.length, a.width, kPlanarSlabHeight_m);
  auto gb = std::make_shared<fcl::Boxd>(b.length, b.width, kPlanarSlabHeight_m);
  fcl::CollisionObjectd oa(ga, BoxTransform(a, 0.0));
  fcl::CollisionObjectd ob(gb, BoxTransform(b, 0.0));
  fcl::DistanceRequestd req;
  req.gjk_solver_type = fcl::GST_INDEP;
  fcl::DistanceResultd res;
  const double d = fcl::distance(&oa, &ob, req, res);
  return std::max(0.0, d);
}

struct CollisionWorld::Impl {
  std::vector<Obstacle> obstacles;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> objects;
  fcl::DynamicAABBTreeCollisionManagerd manager;
};

CollisionWorld::CollisionWorld() : impl_(std::make_unique<Impl>()) {}
CollisionWorld::~CollisionWorld() = default;
CollisionWorld::CollisionWorld(CollisionWorld&&) noexcept = default;
CollisionWorld& CollisionWorld::operator=(CollisionWorld&&) noexcept = default;

void CollisionWorld::Set(std::vector<Obstacle> obstacles) {
  for (size_t i = 0; i < obstacles.size(); ++i) {
    ValidateBox(obstacles[i].box, ("CollisionWorld::Set: obstacle '" + obstacles[i].id + "'").c_str());
  }
  auto impl = std::make_unique<Impl>();
  impl->obstacles = std::move(obstacles);
  std::vector<fcl::CollisionObjectd*> raw;
  for (size_t i = 0; i < impl->obstacles.size(); ++i) {
    const Box& b = impl->obstacles[i].box;
    auto g = std::make_shared<fcl::Boxd>(b.length, b.width, b.height);
    auto obj = std::make_unique<fcl::CollisionObjectd>(g, BoxTransform(b, b.center.z()));
    obj->setUserData(reinterpret_cast<void*>(static_cast<intptr_t>(i)));
    obj->computeAABB();
    raw.push_back(obj.get());
    impl->objects.push_back(std::move(obj));
  }
  if (!raw.empty()) impl->manager.registerObjects(raw);
  impl->manager.setup();
  impl_ = std::move(impl);
}

const std::vector<Obstacle>& CollisionWorld::obstacles() const { return impl_->obstacles; }

std::vector<int> CollisionWorld::Colliding(const Box& query) const {
  ValidateBox(query, "CollisionWorld::Colliding: query");
  std::vector<int> hits;
  if (impl_->objects.empty()) return hits;
  // Broad phase with an AABB slightly inflated by the touch tolerance, then exact test.
  const double inflate = 2.0 * kTouchTolerance_m;
  auto g = std::make_shared<fcl::Boxd>(query.length + inflate, query.width + inflate, query.height + inflate);
  fcl::CollisionObjectd q(g, BoxTransform(query, query.center.z()));
  q.computeAABB();
  struct Data {
    fcl::CollisionObjectd* query;
    std::vector<int>* candidates;
  } data{&q, &hits};
  impl_->manager.collide(&q, &data, [](fcl::CollisionObjectd* o1, fcl::CollisionObjectd* o2, void* p) {
    auto* dd = static_cast<Data*>(p);
    fcl::CollisionObjectd* other = o1 == dd->query ? o2 : o1;
    dd->candidates->push_back(static_cast<int>(reinterpret_cast<intptr_t>(other->getUserData())));
    return false;
  });
  std::sort(hits.begin(), hits.end());
  hits.erase(std::unique(hits.begin(), hits.end()), hits.end());
  std::vector<int> out;
  for (int i : hits) {
    if (BoxesCollide(query, impl_->obstacles[i].box)) out.push_back(i);
  }
  return out;
}

bool CollisionWorld::AnyCollision(const Box& query) const { return !Colliding(query).empty(); }

}  // namespace occloop
