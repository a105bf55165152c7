#include <pcl_semantic/simulation/scene.h>
#include <pcl_semantic/common/errors.h>

#include <cmath>
#include <limits>

namespace pcl_semantic
{
namespace
{
constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;

using Vec3 = Eigen::Vector3d;

/// A gap in a wall: [from, to] along the wall, open from the floor up to `top`
/// (top >= wall height: no lintel).
struct Opening
{
  double from, to, top;
};

/// A straight wall of thickness [across_min, across_max] from `along_min` to `along_max`,
/// floor z0 to z1, with openings; along_x selects the wall direction. Pieces between openings
/// and lintels above them become boxes.
void
addWall(Scene& scene, bool along_x, double along_min, double along_max, double across_min,
        double across_max, double z0, double z1, const std::vector<Opening>& openings)
{
  auto piece = [&](double a0, double a1, double za, double zb) {
    if (a1 - a0 <= 1e-9 || zb - za <= 1e-9)
      return;
    if (along_x)
      scene.addBox(OrientedBox::fromMinMax({a0, across_min, za}, {a1, across_max, zb}));
    else
      scene.addBox(OrientedBox::fromMinMax({across_min, a0, za}, {across_max, a1, zb}));
  };
  double start = along_min;
  for (const Opening& o : openings) {
    piece(start, o.from, z0, z1);
    piece(o.from, o.to, o.top, z1);  // lintel
    start = o.to;
  }
  piece(start, along_max, z0, z1);
}

/// Table: top of size (x0..x1, y0..y1) at height [top_z - thickness, top_z], four round legs.
void
addTable(Scene& scene, double x0, double x1, double y0, double y1, double top_z)
{
  const double thickness = 0.04, leg_radius = 0.025, inset = 0.06;
  scene.addBox(OrientedBox::fromMinMax({x0, y0, top_z - thickness}, {x1, y1, top_z}));
  for (double x : {x0 + inset, x1 - inset})
    for (double y : {y0 + inset, y1 - inset})
      scene.addCylinder(VerticalCylinder(x, y, 0.0, leg_radius, top_z - thickness));
}

/// Ceiling lamp: a flat luminaire (size lx x ly x 0.08) whose top hangs `drop` below the
/// ceiling, on two thin cords.
void
addLamp(Scene& scene, double x, double y, double lx, double ly, double ceiling_z, double drop)
{
  const double height = 0.08, cord_radius = 0.008;
  const double top = ceiling_z - drop;
  scene.addBox(OrientedBox({x, y, top - 0.5 * height}, {0.5 * lx, 0.5 * ly, 0.5 * height}));
  const bool long_x = lx >= ly;
  const double offset = 0.4 * (long_x ? lx : ly);
  for (double s : {-1.0, 1.0}) {
    const double cx = long_x ? x + s * offset : x;
    const double cy = long_x ? y : y + s * offset;
    scene.addCylinder(VerticalCylinder(cx, cy, top, cord_radius, drop));
  }
}

/// A straight ramp: a slab of length x width x thickness rising along +x (turned by yaw about
/// z) at `slope` radians, its lower top edge on the floor at (x_low, y), with a vertical back
/// support under the high end so it reads as a solid wedge-like obstacle.
void
addRamp(Scene& scene, double x_low, double y, double length, double width, double slope,
        double yaw)
{
  const double thickness = 0.10;
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
  // R_y(-slope) lifts the box's +x end.
  const Eigen::Matrix3d rotation =
      turn * Eigen::AngleAxisd(-slope, Vec3::UnitY()).toRotationMatrix();
  const Vec3 forward = turn * Vec3::UnitX();
  // Lower top edge at z = 0: centre = edge + R (L/2, 0, -t/2).
  const Vec3 low_edge(x_low, y, 0.0);
  const Vec3 center = low_edge + rotation * Vec3(0.5 * length, 0.0, -0.5 * thickness);
  scene.addBox(OrientedBox(center, {0.5 * length, 0.5 * width, 0.5 * thickness}, rotation));
  // Support: x in [Lc - 0.10, Lc - 0.02] back from the high edge (Lc = L cos slope); its top
  // at (Lc - 0.10) tan(slope) stays between the slab's underside and its top surface.
  const double run = length * std::cos(slope);
  const double support_height = (run - 0.10) * std::tan(slope);
  const double support_mid = run - 0.06;
  scene.addBox(OrientedBox(low_edge + forward * support_mid + Vec3(0.0, 0.0, 0.5 * support_height),
                           {0.04, 0.5 * width, 0.5 * support_height}, turn));
}

/// A thin plate lying on the floor, tilted by roll/pitch (radians), half sunk into the floor.
void
addFloorPlate(Scene& scene, double x, double y, double lx, double ly, double yaw, double roll,
              double pitch)
{
  const Eigen::Matrix3d rotation =
      (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
       Eigen::AngleAxisd(roll, Vec3::UnitX()))
          .toRotationMatrix();
  scene.addBox(OrientedBox({x, y, 0.0}, {0.5 * lx, 0.5 * ly, 0.02}, rotation));
}
} // namespace

Scene::Scene(const std::string& name) : name_(name) {}

std::vector<std::string>
Scene::knownNames() { return {"corridor", "arena"}; }

Scene
Scene::byName(const std::string& name)
{
  if (name == "corridor")
    return corridor();
  if (name == "arena")
    return arena();
  std::string known;
  for (const std::string& n : knownNames())
    known += (known.empty() ? "" : ", ") + n;
  throw InputError("unknown scene '" + name + "' (known scenes: " + known + ")");
}

void
Scene::setRoute(const std::vector<Eigen::Vector3d>& waypoints, bool loop)
{
  if (waypoints.size() < 2)
    throw InputError("scene '" + name_ + "': a route needs at least 2 waypoints");
  for (std::size_t i = 1; i < waypoints.size(); ++i)
    if ((waypoints[i] - waypoints[i - 1]).head<2>().norm() < 1e-6)
      throw InputError("scene '" + name_ + "': route waypoints " + std::to_string(i - 1) +
                       " and " + std::to_string(i) + " coincide");
  route_ = waypoints;
  route_is_loop_ = loop;
}

bool
Scene::intersectRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                    double max_distance, RayHit& hit) const
{
  bool found = false;
  hit.distance = max_distance;
  RayHit candidate;
  for (const OrientedBox& box : boxes_)
    if (box.intersect(origin, direction, candidate) && candidate.distance <= hit.distance) {
      hit = candidate;
      found = true;
    }
  for (const VerticalCylinder& cylinder : cylinders_)
    if (cylinder.intersect(origin, direction, candidate) && candidate.distance <= hit.distance) {
      hit = candidate;
      found = true;
    }
  return found;
}

bool
Scene::contains(const Eigen::Vector3d& p) const
{
  for (const OrientedBox& box : boxes_)
    if (box.contains(p))
      return true;
  for (const VerticalCylinder& cylinder : cylinders_)
    if (cylinder.contains(p))
      return true;
  return false;
}

double
Scene::nearestSurface(const Eigen::Vector3d& p, Eigen::Vector3d* normal) const
{
  double best = std::numeric_limits<double>::infinity();
  for (const OrientedBox& box : boxes_) {
    const double d = box.distanceToSurface(p);
    if (d < best) {
      best = d;
      if (normal)
        *normal = box.normalNearest(p);
    }
  }
  for (const VerticalCylinder& cylinder : cylinders_) {
    const double d = cylinder.distanceToSurface(p);
    if (d < best) {
      best = d;
      if (normal)
        *normal = cylinder.normalNearest(p);
    }
  }
  return best;
}

// ----------------------------------------------------------------------------- corridor

Scene
Scene::corridor()
{
  Scene s("corridor");
  const double ceiling = 2.6, door_top = 2.0, wall = 0.1;

  // Floor and ceiling slabs over the whole building part (corridor, lab, office).
  s.addBox(OrientedBox::fromMinMax({-2.2, -4.3, -0.1}, {22.2, 7.3, 0.0}));
  s.addBox(OrientedBox::fromMinMax({-2.2, -4.3, ceiling}, {22.2, 7.3, ceiling + 0.1}));

  // Corridor walls (corridor y in [-1, 1]); doors of other rooms are closed and recessed,
  // the lab door (x 9..10, north) and an office door (x 15..16, south) are open.
  addWall(s, true, -2.1, 22.1, -1.0 - wall, -1.0, 0.0, ceiling,
          {{3.0, 4.0, door_top}, {11.0, 12.0, door_top}, {15.0, 16.0, door_top}});
  addWall(s, true, -2.1, 22.1, 1.0, 1.0 + wall, 0.0, ceiling,
          {{2.0, 3.0, door_top}, {9.0, 10.0, door_top}, {17.0, 18.0, door_top}});
  addWall(s, false, -1.1, 1.1, -2.0 - wall, -2.0, 0.0, ceiling, {});  // west end
  addWall(s, false, -1.1, 1.1, 22.0, 22.0 + wall, 0.0, ceiling, {});  // east end
  // Closed door leaves, flush with the far side of the wall (6 cm recess).
  for (double x0 : {3.0, 11.0})
    s.addBox(OrientedBox::fromMinMax({x0, -1.1, 0.0}, {x0 + 1.0, -1.06, door_top - 0.02}));
  for (double x0 : {2.0, 17.0})
    s.addBox(OrientedBox::fromMinMax({x0, 1.06, 0.0}, {x0 + 1.0, 1.1, door_top - 0.02}));

  // Pilasters break the corridor's symmetry along its axis.
  for (double x : {1.5, 7.0, 13.5, 19.0})
    s.addBox(OrientedBox::fromMinMax({x - 0.15, -1.0, 0.0}, {x + 0.15, -0.88, ceiling}));
  for (double x : {0.5, 6.0, 12.5, 15.5, 20.5})
    s.addBox(OrientedBox::fromMinMax({x - 0.15, 0.88, 0.0}, {x + 0.15, 1.0, ceiling}));

  // Corridor clutter.
  s.addBox(OrientedBox::fromMinMax({8.0, -1.0, 0.0}, {8.8, -0.6, 1.3}));     // cabinet
  s.addBox(OrientedBox::fromMinMax({4.0, 0.9, 0.15}, {5.0, 1.0, 0.75}));     // radiator
  s.addBox(OrientedBox::standing(6.6, 0.78, 0.0, 0.5, 0.3, 0.4, 0.1));       // box
  s.addBox(OrientedBox::standing(20.5, -0.62, 0.0, 0.6, 0.45, 0.5, 0.0));    // box stack
  s.addBox(OrientedBox::standing(20.5, -0.65, 0.5, 0.4, 0.35, 0.3, 0.3));
  s.addBox(OrientedBox::fromMinMax({13.0, 0.62, 0.40}, {14.2, 0.95, 0.45})); // bench seat
  for (double x : {13.05, 14.05})
    s.addBox(OrientedBox::fromMinMax({x, 0.65, 0.0}, {x + 0.1, 0.92, 0.40}));
  s.addCylinder(VerticalCylinder(0.8, -0.88, 0.0, 0.08, 0.6));               // extinguisher
  for (double x = -0.5; x < 21.0; x += 3.0)
    addLamp(s, x, 0.0, 1.2, 0.25, ceiling, 0.32);

  // Laboratory north of the corridor: x in [6, 14], y in [1.1, 7.1].
  addWall(s, false, 1.1, 7.2, 5.9, 6.0, 0.0, ceiling, {});     // west
  addWall(s, false, 1.1, 7.2, 14.0, 14.1, 0.0, ceiling, {});   // east
  addWall(s, true, 5.9, 14.1, 7.1, 7.2, 0.0, ceiling, {});     // north
  s.addBox(OrientedBox::fromMinMax({10.0, 1.1, 0.0}, {10.04, 1.95, door_top - 0.02}));  // open door
  addTable(s, 9.0, 11.5, 4.1, 4.9, 0.76);     // centre table (the route loops around it)
  addTable(s, 6.2, 7.4, 4.6, 6.2, 0.76);      // west table
  addTable(s, 11.2, 13.8, 1.2, 1.9, 0.76);    // desk along the south wall
  s.addBox(OrientedBox::standing(10.0, 4.5, 0.76, 0.4, 0.3, 0.25, 0.3));  // device on table
  s.addBox(OrientedBox::fromMinMax({9.0, 6.7, 0.0}, {12.0, 7.1, 2.0}));   // shelves
  s.addBox(OrientedBox::standing(13.4, 2.7, 0.0, 0.5, 0.5, 0.5, 0.2));    // boxes
  s.addBox(OrientedBox::standing(13.4, 6.3, 0.0, 0.6, 0.4, 0.8, 0.0));
  s.addCylinder(VerticalCylinder(6.4, 1.6, 0.0, 0.2, 0.5));               // bin
  for (double x : {8.0, 12.0})
    addLamp(s, x, 4.5, 0.25, 1.2, ceiling, 0.32);

  // Office south of the corridor: x in [14.5, 18.5], y in [-4.1, -1.1].
  addWall(s, false, -4.2, -1.1, 14.4, 14.5, 0.0, ceiling, {});
  addWall(s, false, -4.2, -1.1, 18.5, 18.6, 0.0, ceiling, {});
  addWall(s, true, 14.4, 18.6, -4.2, -4.1, 0.0, ceiling, {});
  s.addBox(OrientedBox::fromMinMax({16.0, -1.95, 0.0}, {16.04, -1.1, door_top - 0.02}));  // open door
  addTable(s, 16.5, 18.3, -4.0, -3.2, 0.74);
  s.addBox(OrientedBox::fromMinMax({14.6, -4.0, 0.0}, {15.2, -3.5, 1.8}));  // cabinet

  s.setRoute({{0.0, 0.0, 0.0},
              {9.5, 0.0, 0.0},
              {9.5, 3.5, 0.0},   // through the lab door
              {12.5, 3.5, 0.0},
              {12.5, 5.5, 0.0},
              {8.0, 5.5, 0.0},
              {8.0, 3.5, 0.0},
              {9.5, 3.5, 0.0},
              {9.5, 0.0, 0.0},   // back into the corridor
              {19.0, 0.0, 0.0}},
             false);
  return s;
}

// -------------------------------------------------------------------------------- arena

Scene
Scene::arena()
{
  Scene s("arena");
  const double hall_ceiling = 4.0, arena_wall = 1.2, thin = 0.06;

  // The hall: floor, ceiling with beams, walls.
  s.addBox(OrientedBox::fromMinMax({-2.1, -2.1, -0.1}, {14.1, 10.1, 0.0}));
  s.addBox(OrientedBox::fromMinMax({-2.1, -2.1, hall_ceiling}, {14.1, 10.1, hall_ceiling + 0.1}));
  addWall(s, true, -2.1, 14.1, -2.1, -2.0, 0.0, hall_ceiling, {});
  addWall(s, true, -2.1, 14.1, 10.0, 10.1, 0.0, hall_ceiling, {});
  addWall(s, false, -2.0, 10.0, -2.1, -2.0, 0.0, hall_ceiling, {});
  addWall(s, false, -2.0, 10.0, 14.0, 14.1, 0.0, hall_ceiling, {});
  for (double x : {2.0, 6.0, 10.0})
    s.addBox(OrientedBox::fromMinMax({x - 0.15, -2.0, 3.6}, {x + 0.15, 10.0, hall_ceiling}));

  // Arena boundary: 1.2 m partial walls with gaps (x in [0, 12], y in [0, 8]).
  addWall(s, true, 0.0, 12.0, -thin, 0.0, 0.0, arena_wall, {{5.0, 6.0, arena_wall}});
  addWall(s, true, 0.0, 12.0, 8.0, 8.0 + thin, 0.0, arena_wall, {{8.0, 9.0, arena_wall}});
  addWall(s, false, 0.0, 8.0, -thin, 0.0, 0.0, arena_wall, {{5.5, 6.5, arena_wall}});
  addWall(s, false, 0.0, 8.0, 12.0, 12.0 + thin, 0.0, arena_wall, {{1.0, 2.0, arena_wall}});

  // Inside the route loop, south-west: a 15° ramp (top labelled floor), a box stack, a plate.
  addRamp(s, 2.55, 2.6, 2.2, 1.0, 15.0 * kDegToRad, 0.0);
  s.addBox(OrientedBox::standing(5.4, 2.5, 0.0, 0.8, 0.8, 0.6, 0.3));
  s.addBox(OrientedBox::standing(5.4, 2.5, 0.6, 0.5, 0.5, 0.4, -0.2));
  addFloorPlate(s, 2.0, 2.0, 0.9, 0.7, 0.4, 5.0 * kDegToRad, 0.0);

  // South-east: a 30° ramp and a slab leaning against the arena wall (objects), a partial
  // interior wall, a turned box.
  addRamp(s, 9.1, 2.2, 1.6, 1.0, 30.0 * kDegToRad, 0.0);
  {
    const double slab_height = 1.0, lean = 35.0 * kDegToRad;
    // Rotation about x by +lean tilts the slab's top towards -y (the wall at y = 0).
    const Eigen::Matrix3d r = Eigen::AngleAxisd(lean, Vec3::UnitX()).toRotationMatrix();
    const Vec3 foot(10.0, 0.62, 0.0);
    s.addBox(OrientedBox(foot + r * Vec3(0.0, 0.0, 0.5 * slab_height), {0.75, 0.025, 0.5 * slab_height}, r));
  }
  s.addBox(OrientedBox::fromMinMax({8.2, 0.5, 0.0}, {8.25, 2.8, 0.9}));
  s.addBox(OrientedBox::standing(11.2, 2.9, 0.0, 0.6, 0.6, 0.6, 0.4));

  // North-east, inside the loop: a partial wall, pillars up to the ceiling, a drum, a box,
  // a tilted plate.
  s.addBox(OrientedBox::fromMinMax({5.0, 5.475, 0.0}, {8.0, 5.525, 1.0}));
  s.addCylinder(VerticalCylinder(9.0, 5.5, 0.0, 0.15, hall_ceiling));
  s.addCylinder(VerticalCylinder(10.0, 5.0, 0.0, 0.15, hall_ceiling));
  s.addCylinder(VerticalCylinder(5.3, 5.0, 0.0, 0.3, 0.9));
  s.addBox(OrientedBox::standing(6.0, 6.1, 0.0, 0.6, 0.4, 0.5, 0.6));
  addFloorPlate(s, 7.0, 6.0, 1.0, 0.7, 0.0, 6.0 * kDegToRad, 0.0);

  // North-west, outside the loop: a low platform (underside labelled ceiling), a drum, a plate.
  addTable(s, 1.4, 2.6, 5.5, 6.5, 0.6);
  s.addCylinder(VerticalCylinder(1.0, 7.2, 0.0, 0.25, 0.8));
  addFloorPlate(s, 2.3, 5.0, 0.8, 0.6, 0.5, 4.0 * kDegToRad, -3.0 * kDegToRad);
  s.addBox(OrientedBox::standing(5.0, 7.8, 0.0, 2.0, 0.3, 0.3, 0.0));  // fallen beam

  s.setRoute({{1.0, 1.0, 0.0},
              {7.0, 1.0, 0.0},
              {7.0, 4.0, 0.0},
              {11.0, 4.0, 0.0},
              {11.0, 7.0, 0.0},
              {4.0, 7.0, 0.0},
              {4.0, 4.0, 0.0},
              {1.0, 4.0, 0.0}},
             true);
  return s;
}
} // namespace pcl_semantic
