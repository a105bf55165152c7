#pragma once
/// \file scene.h
/// A static simulated world (map frame, metres, z up) made of solid primitives, plus the
/// drivable route a simulated robot follows through it.
///
/// Built-in scenes (Scene::byName):
///  - "corridor": an office corridor with a laboratory, as in the paper's Fig. 6. Floor at
///    z = 0, ceiling at z = 2.6. Corridor along x (x in [-2, 22], y in [-1, 1]) with
///    closed doors in recesses, pilasters, a cabinet, boxes, a bench, a fire extinguisher and
///    ceiling lamps hanging 0.32 m below the ceiling every 3 m; an open door at x in [9, 10]
///    leads north into the laboratory (x in [6, 14], y in [1.1, 7.1]: tables with legs,
///    shelves, boxes, a bin, lamps), another one at x in [15, 16] south into an office.
///    Route: (0,0) -> (9.5,0) -> through the lab door -> a loop around the lab's centre table
///    -> back into the corridor -> (19,0); 39 m, driven back and forth.
///  - "arena": a rescue arena (x in [0, 12], y in [0, 8], 1.2 m high partial walls with gaps)
///    inside a hall (floor z = 0, ceiling z = 4.0): a 15° ramp (its top counts as floor), a
///    30° ramp and a leaning slab (objects), stacked and turned boxes, pillars up to the
///    ceiling, drums, a low platform (its underside counts as ceiling), tilted floor plates.
///    Route: a closed 32 m loop, driven round and round.
///
/// Route waypoints are (x, y, ground z); consecutive waypoints are joined by straight lines.

#include <pcl_semantic/simulation/scene_primitives.h>

#include <string>
#include <vector>

namespace pcl_semantic
{
class Scene
{
public:
  explicit Scene(const std::string& name = "custom");

  /// A built-in scene by name; throws InputError listing the known names otherwise.
  static Scene
  byName(const std::string& name);
  static std::vector<std::string>
  knownNames();
  static Scene
  corridor();
  static Scene
  arena();

  const std::string& getName() const { return name_; }

  void addBox(const OrientedBox& box) { boxes_.push_back(box); }
  void addCylinder(const VerticalCylinder& cylinder) { cylinders_.push_back(cylinder); }
  const std::vector<OrientedBox>& getBoxes() const { return boxes_; }
  const std::vector<VerticalCylinder>& getCylinders() const { return cylinders_; }

  /// The robot route: waypoints (x, y, ground z). A loop route is driven round and round
  /// (last waypoint joined to the first), an open one back and forth.
  void setRoute(const std::vector<Eigen::Vector3d>& waypoints, bool loop);
  const std::vector<Eigen::Vector3d>& getRoute() const { return route_; }
  bool isRouteLoop() const { return route_is_loop_; }

  /// Nearest hit of a ray (unit direction) over all primitives, up to max_distance.
  /// Brute force and exact; the simulator uses a culled equivalent per scan.
  bool
  intersectRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
               double max_distance, RayHit& hit) const;

  /// True if p is inside (or on) any primitive.
  bool
  contains(const Eigen::Vector3d& p) const;

  /// Distance from p to the nearest primitive surface and that surface's outward normal
  /// (infinite distance for an empty scene).
  double
  nearestSurface(const Eigen::Vector3d& p, Eigen::Vector3d* normal = nullptr) const;

private:
  std::string name_;
  std::vector<OrientedBox> boxes_;
  std::vector<VerticalCylinder> cylinders_;
  std::vector<Eigen::Vector3d> route_;
  bool route_is_loop_ = false;
};
} // namespace pcl_semantic
