#include <pcl_semantic/classification/self_hit_region.h>
#include <pcl_semantic/common/errors.h>

#include "../common/horizontal_plane.h"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <random>
#include <unordered_map>

namespace pcl_semantic
{
namespace
{
/// The far shell R … kFarFactor·R: beyond any robot, used for the motion check and the
/// compactness test.
constexpr double kFarFactor = 4.0;
/// Floor / ceiling planes: points at least this far from the sensor's axis (beyond most robots'
/// footprint, so that a robot's top does not outnumber the floor), normal within 15° of the
/// vertical (3° tilt of uneven ground and margin), inliers within 5 cm (1.7σ at σ = 30 mm).
constexpr double kPlaneMinHorizontal = 1.0;
constexpr double kMaxPlaneTilt = 15.0 * M_PI / 180.0;
constexpr double kPlaneTolerance = 0.05;
/// A robot's parts reach at most this far above its scanner (m): a camera or antenna mast.
constexpr double kMaxPartAboveSensor = 0.5;
/// More persistent far voxels than this share: the scans did not move.
constexpr double kMaxStaticFraction = 0.5;

std::string
number(double x)
{
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3g", x);
  return buf;
}

double
median(std::vector<double> values)
{
  if (values.empty())
    return std::nan("");
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}
/// Calls `visit` on `key` and its 26 neighbours (SelfHitRegion::voxelKey's packing: 21 bits
/// per axis), in a fixed order.
template <typename Visit>
void
forEachNeighbour(std::int64_t key, const Visit& visit)
{
  const std::int64_t dx = std::int64_t(1) << 42, dy = std::int64_t(1) << 21, dz = 1;
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j)
      for (int k = -1; k <= 1; ++k)
        visit(key + i * dx + j * dy + k * dz);
}

/// The centre of a voxel from its key (the inverse of SelfHitRegion::voxelKey), sensor frame.
struct VoxelCentre
{
  double voxel_size;
  Eigen::Vector3d
  operator()(std::int64_t key) const // a value, not an Eigen expression
  {
    const std::int64_t cell_mask = (std::int64_t(1) << 21) - 1;
    return Eigen::Vector3d(double(((key >> 42) & cell_mask) - (1 << 20)) + 0.5,
                           double(((key >> 21) & cell_mask) - (1 << 20)) + 0.5,
                           double((key & cell_mask) - (1 << 20)) + 0.5) * voxel_size;
  }
};

/// One scan's part in learning: its floor and ceiling planes and the voxels its other points
/// occupy within the far shell.
struct ScanOccupancy
{
  bool has_points = false; ///< any finite point within the far shell
  detail::HorizontalPlane floor, ceiling;
  std::unordered_set<std::int64_t> voxels;
};

/// The occupancy of one scan: points within `far` of its sensor; the floor (ceiling) fitted to
/// those more than `floor_margin` below (above) the sensor and `plane_min_horizontal` from its
/// axis; the voxels (`key_of`) of the points off both planes by more than the margin.
template <typename KeyOf>
ScanOccupancy
occupancyOf(const pcl::PointCloud<pcl::PointXYZ>& scan, double far, double plane_min_horizontal, double floor_margin,
            const KeyOf& key_of)
{
  ScanOccupancy occupancy;
  const Eigen::Vector3d origin = scan.sensor_origin_.head<3>().cast<double>();
  std::vector<Eigen::Vector3d> points, below, above;
  for (const auto& p : scan) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      continue;
    const Eigen::Vector3d d = p.getVector3fMap().cast<double>() - origin;
    if (d.norm() > far)
      continue;
    points.push_back(d);
    if (std::hypot(d.x(), d.y()) >= plane_min_horizontal) {
      if (d.z() < -floor_margin)
        below.push_back(d);
      else if (d.z() > floor_margin)
        above.push_back(d);
    }
  }
  if (points.empty())
    return occupancy;
  occupancy.has_points = true;
  occupancy.floor = detail::fitHorizontalPlane(below, kPlaneTolerance, kMaxPlaneTilt);
  occupancy.ceiling = detail::fitHorizontalPlane(above, kPlaneTolerance, kMaxPlaneTilt);
  const detail::HorizontalPlane& floor_plane = occupancy.floor;
  const detail::HorizontalPlane& ceiling_plane = occupancy.ceiling;
  for (const auto& d : points)
    if (!(floor_plane.found && std::abs(floor_plane.offset(d)) <= floor_margin) &&
        !(ceiling_plane.found && std::abs(ceiling_plane.offset(d)) <= floor_margin))
      occupancy.voxels.insert(key_of(d));
  return occupancy;
}

/// Why `n` scans with points (fewer than `min_scans`) learn nothing.
std::string
tooFewScansMessage(std::size_t n, int min_scans)
{
  return n == 0   ? "no scan with points: nothing learned"
         : n == 1 ? "one scan has nothing to learn from (a self-hit is what stays fixed while the "
                    "robot moves): nothing learned"
                  : std::to_string(n) + " scans are too few to tell the robot from scenery that stayed "
                    "put (" + std::to_string(min_scans) + " needed): nothing learned";
}

/// Why scans whose far voxels stayed put (`static_fraction` of them, `max_range` .. `far` m
/// from the sensor, in `required` of `n` scans) learn nothing.
std::string
didNotMoveMessage(double static_fraction, double max_range, double far, int required, std::size_t n)
{
  return number(100.0 * static_fraction) + " % of the voxels " + number(max_range) + " .. " + number(far) +
         " m from the sensor are the same in " + std::to_string(required) + " of " + std::to_string(n) +
         " scans: the scans did not move, nothing learned";
}

/// How many scans occupy each voxel.
std::unordered_map<std::int64_t, int>
scansPerVoxel(const std::vector<std::unordered_set<std::int64_t>>& voxels)
{
  std::unordered_map<std::int64_t, int> counts;
  for (const auto& set : voxels)
    for (const auto key : set)
      ++counts[key];
  return counts;
}

/// The voxels occupied in at least `required` scans, and for the motion check how many of the
/// occupied and of those are beyond `max_range` (far).
struct PersistentVoxels
{
  std::unordered_set<std::int64_t> keys;
  std::size_t far_occupied = 0, far_persistent = 0;
};

PersistentVoxels
persistentVoxels(const std::unordered_map<std::int64_t, int>& counts, int required, const VoxelCentre& centre,
                 double max_range)
{
  PersistentVoxels persistent;
  for (const auto& [key, count] : counts) {
    const bool is_far = centre(key).norm() > max_range;
    persistent.far_occupied += is_far;
    if (count >= required) {
      persistent.keys.insert(key);
      persistent.far_persistent += is_far;
    }
  }
  return persistent;
}

/// The persistent voxels that can be a robot's. A robot is compact and carries its scanner on
/// top. A piece of persistent voxels is followed on through the voxels occupied in at least
/// `often` scans (half of them: a wall goes on where it is sampled too sparsely to be in every
/// scan; around a robot part there is free space or changing scenery); if it reaches beyond
/// `max_range`, the ceiling or higher above the sensor than a robot's parts, it is scenery that
/// stayed put (a wall beside a straight drive) and counted in `pieces_dropped`.
std::unordered_set<std::int64_t>
robotPieces(const std::unordered_set<std::int64_t>& persistent, const std::unordered_map<std::int64_t, int>& counts,
            int often, const VoxelCentre& centre, double max_range, double ceiling_level, double floor_margin,
            std::size_t& pieces_dropped)
{
  const auto isOften = [&](std::int64_t key) {
    const auto it = counts.find(key);
    return it != counts.end() && it->second >= often;
  };
  std::unordered_set<std::int64_t> visited, kept;
  for (const auto seed : persistent) {
    if (!visited.insert(seed).second)
      continue;
    std::vector<std::int64_t> piece, stack{seed};
    bool reaches_far = false;
    double top = -std::numeric_limits<double>::infinity();
    while (!stack.empty()) {
      const std::int64_t key = stack.back();
      stack.pop_back();
      if (persistent.count(key))
        piece.push_back(key);
      const Eigen::Vector3d c = centre(key);
      reaches_far |= c.norm() > max_range;
      top = std::max(top, c.z());
      forEachNeighbour(key, [&](std::int64_t next) {
        if (isOften(next) && visited.insert(next).second)
          stack.push_back(next);
      });
    }
    // kMaxPartAboveSensor leaves room for a camera or an antenna above the scanner.
    const bool reaches_up =
        top > kMaxPartAboveSensor || (std::isfinite(ceiling_level) && top >= ceiling_level - 2.0 * floor_margin);
    if (reaches_far || reaches_up)
      ++pieces_dropped;
    else
      kept.insert(piece.begin(), piece.end());
  }
  return kept;
}
} // namespace

void
SelfHitRegion::setBox(const Eigen::Vector3f& min, const Eigen::Vector3f& max)
{
  if (!min.allFinite() || !max.allFinite())
    throw InputError("SelfHitRegion: robot box corners must be finite");
  const char* axis[] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k)
    if (!(min[k] < max[k]))
      throw InputError(std::string("SelfHitRegion: robot box needs min < max on every axis, got ") + axis[k] +
                       "min " + number(min[k]) + " >= " + axis[k] + "max " + number(max[k]));
  box_min_ = min;
  box_max_ = max;
  has_box_ = true;
}

void
SelfHitRegion::setCylinder(double radius, double z_min, double z_max)
{
  if (!(radius > 0.0 && std::isfinite(radius)) || !std::isfinite(z_min) || !std::isfinite(z_max) ||
      !(z_min < z_max))
    throw InputError("artefact region needs radius > 0 and z_min < z_max (finite), got radius " + number(radius) +
                     ", z " + number(z_min) + " .. " + number(z_max));
  cylinder_radius_ = radius;
  cylinder_z_min_ = z_min;
  cylinder_z_max_ = z_max;
  has_cylinder_ = true;
}

void
SelfHitRegion::setVoxelSize(double size)
{
  if (!(size > 0.0 && size <= 1.0))
    throw InputError("SelfHitRegion: voxel size must lie in (0, 1] m, got " + number(size));
  voxel_size_ = size;
}

void
SelfHitRegion::setPersistence(double fraction)
{
  if (!(fraction > 0.0 && fraction <= 1.0))
    throw InputError("SelfHitRegion: persistence must lie in (0, 1], got " + number(fraction));
  persistence_ = fraction;
}

void
SelfHitRegion::setMaxRange(double range)
{
  if (!(range > 0.0 && range <= 100.0))
    throw InputError("SelfHitRegion: max range must lie in (0, 100] m, got " + number(range));
  max_range_ = range;
}

void
SelfHitRegion::setFloorMargin(double margin)
{
  if (!(margin >= 0.0 && margin <= 10.0))
    throw InputError("SelfHitRegion: floor margin must lie in [0, 10] m, got " + number(margin));
  floor_margin_ = margin;
}

void
SelfHitRegion::setMinScans(int scans)
{
  if (scans < 2)
    throw InputError("SelfHitRegion: min scans must be at least 2, got " + std::to_string(scans));
  min_scans_ = scans;
}

std::int64_t
SelfHitRegion::voxelKey(const Eigen::Vector3d& d) const
{
  // 21 bits per axis, offset so that negative cells pack too (|d| ≤ 400 m at 1 cm voxels).
  const auto cell = [&](double x) { return static_cast<std::int64_t>(std::floor(x / voxel_size_)) + (1 << 20); };
  return (cell(d.x()) << 42) | (cell(d.y()) << 21) | cell(d.z());
}

bool
SelfHitRegion::inFloorOrCeilingBand(double height) const
{
  return (std::isfinite(floor_level_) && std::abs(height - floor_level_) <= floor_margin_) ||
         (std::isfinite(ceiling_level_) && std::abs(height - ceiling_level_) <= floor_margin_);
}

void
SelfHitRegion::clearLearned()
{
  learned_.clear();
  persistent_count_ = 0;
  floor_level_ = ceiling_level_ = std::nan("");
  static_fraction_ = 0.0;
  learn_message_ = "nothing learned";
}

bool
SelfHitRegion::learn(const std::vector<Cloud::ConstPtr>& scans)
{
  for (std::size_t k = 0; k < scans.size(); ++k)
    if (!scans[k])
      throw InputError("SelfHitRegion::learn: scan " + std::to_string(k) + " of " + std::to_string(scans.size()) +
                       " is null");
  clearLearned();
  const double far = kFarFactor * max_range_;
  // Per scan: its floor and ceiling planes (fixed in the sensor frame only because the floor
  // is level, so never self-hits), then the voxels its other points occupy within 4R.
  std::vector<std::unordered_set<std::int64_t>> voxels;
  std::vector<double> floor_heights, ceiling_heights;
  const double plane_min_horizontal = std::min(kPlaneMinHorizontal, max_range_);
  const auto key_of = [this](const Eigen::Vector3d& d) { return voxelKey(d); };
  for (const auto& scan : scans) {
    ScanOccupancy occupancy = occupancyOf(*scan, far, plane_min_horizontal, floor_margin_, key_of);
    if (!occupancy.has_points)
      continue; // a scan without points near the sensor says nothing
    if (occupancy.floor.found)
      floor_heights.push_back(occupancy.floor.c);
    if (occupancy.ceiling.found)
      ceiling_heights.push_back(occupancy.ceiling.c);
    voxels.push_back(std::move(occupancy.voxels));
  }
  const std::size_t n = voxels.size();
  if (n < static_cast<std::size_t>(min_scans_)) {
    learn_message_ = tooFewScansMessage(n, min_scans_);
    return false;
  }
  // The levels under and over the sensor's axis, for the points marked later.
  floor_level_ = median(floor_heights);
  ceiling_level_ = median(ceiling_heights);

  // Persistent: occupied by at least ⌈f·N⌉ scans.
  const int required = std::max(2, static_cast<int>(std::ceil(persistence_ * n - 1e-9)));
  const std::unordered_map<std::int64_t, int> counts = scansPerVoxel(voxels);
  const VoxelCentre centre{voxel_size_};
  const PersistentVoxels persistent = persistentVoxels(counts, required, centre, max_range_);
  // Motion check: beyond any robot, the world must change between the scans.
  static_fraction_ = persistent.far_occupied ? double(persistent.far_persistent) / persistent.far_occupied : 0.0;
  if (static_fraction_ > kMaxStaticFraction) {
    learn_message_ = didNotMoveMessage(static_fraction_, max_range_, far, required, n);
    floor_level_ = ceiling_level_ = std::nan("");
    return false;
  }
  const int often = std::max(2, static_cast<int>(std::ceil(0.5 * n - 1e-9)));
  std::size_t pieces_dropped = 0;
  const std::unordered_set<std::int64_t> kept =
      robotPieces(persistent.keys, counts, often, centre, max_range_, ceiling_level_, floor_margin_, pieces_dropped);
  persistent_count_ = kept.size();
  // Grown by one voxel: the ±3σ noise tails of the robot's surfaces reach the next voxel.
  for (const auto key : kept)
    forEachNeighbour(key, [&](std::int64_t next) { learned_.insert(next); });
  learn_message_ = std::to_string(persistent_count_) + " voxels of " + number(voxel_size_) + " m within " +
                   number(max_range_) + " m fixed in " + std::to_string(required) + " of " + std::to_string(n) +
                   " scans; " + std::to_string(pieces_dropped) + " fixed piece(s) reaching beyond " +
                   number(max_range_) + " m, the ceiling or 0.5 m above the sensor left out as scenery (floor level " +
                   (std::isfinite(floor_level_) ? number(floor_level_) + " m" : "none") + ", ceiling level " +
                   (std::isfinite(ceiling_level_) ? number(ceiling_level_) + " m" : "none") + ", " +
                   number(100.0 * static_fraction_) + " % of the far voxels fixed)";
  return true;
}

bool
SelfHitRegion::contains(const Eigen::Vector3d& d, const Eigen::Vector3d& up) const
{
  if (has_box_ && (d.cast<float>().array() >= box_min_.array()).all() &&
      (d.cast<float>().array() <= box_max_.array()).all())
    return true;
  if (has_cylinder_) {
    const double h = d.dot(up);
    if ((d - h * up).squaredNorm() <= cylinder_radius_ * cylinder_radius_ && h >= cylinder_z_min_ &&
        h <= cylinder_z_max_)
      return true;
  }
  if (learned_.empty() || d.cwiseAbs().maxCoeff() > max_range_ + voxel_size_ || inFloorOrCeilingBand(d.z()))
    return false;
  return learned_.count(voxelKey(d)) > 0;
}

std::size_t
SelfHitRegion::markArtefacts(pcl::PointCloud<PointXYZSemantic>& labelled) const
{
  if (empty())
    return 0;
  const Eigen::Vector3d origin = labelled.sensor_origin_.head<3>().cast<double>();
  std::size_t marked = 0;
  for (auto& p : labelled) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      continue;
    if (contains(p.getVector3fMap().cast<double>() - origin)) {
      setSemanticLabel(p, SemanticLabel::Artefact);
      ++marked;
    }
  }
  return marked;
}
} // namespace pcl_semantic
