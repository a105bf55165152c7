#include <pcl_semantic/io/kitti_reader.h>
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/common/median.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numeric>
#include <sstream>

namespace fs = std::filesystem;

namespace pcl_semantic
{
namespace
{
constexpr double kRadToDeg = 180.0 / M_PI;
constexpr std::size_t kBytesPerPoint = 4 * sizeof(float);  // x y z reflectance

/// Angle wrapped to (-180, 180].
double
wrap180(double deg)
{
  double d = std::fmod(deg, 360.0);
  if (d > 180.0)
    d -= 360.0;
  if (d <= -180.0)
    d += 360.0;
  return d;
}

/// Angle wrapped to [0, 360).
double
wrap360(double deg)
{
  double d = std::fmod(deg, 360.0);
  if (d < 0.0)
    d += 360.0;
  return d >= 360.0 ? 0.0 : d;
}

/// A 3x4 row-major [R | t] as a rigid transform; `where` names file and line in errors.
Eigen::Isometry3d
rigidFrom3x4(const Eigen::Matrix<double, 3, 4>& m, const std::string& where)
{
  if (!m.allFinite())
    throw InputError(where + ": non-finite value");
  const Eigen::Matrix3d r = m.leftCols<3>();
  // KITTI writes 6-9 significant digits: allow that much deviation from a rotation.
  if ((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3 || r.determinant() < 0.0)
    throw InputError(where + ": the 3x3 part is not a rotation");
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::Quaterniond(r).normalized().toRotationMatrix();
  pose.translation() = m.col(3);
  return pose;
}

/// Reads exactly 12 numbers (a row-major 3x4 matrix) from `fields`; false if there are fewer
/// or more.
bool
read3x4(std::istringstream& fields, Eigen::Matrix<double, 3, 4>& m)
{
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c)
      if (!(fields >> m(r, c)))
        return false;
  std::string extra;
  return !(fields >> extra);
}

} // namespace

pcl::PointCloud<pcl::PointXYZI>::Ptr
readKittiBin(const std::string& path)
{
  std::error_code ec;
  if (!fs::exists(path, ec))
    throw IoError(path + ": no such file");
  if (fs::is_directory(path, ec))
    throw IoError(path + ": is a directory, expected a KITTI .bin file");
  const auto bytes = fs::file_size(path, ec);
  if (ec)
    throw IoError(path + ": cannot read size (" + ec.message() + ")");
  if (bytes % kBytesPerPoint != 0)
    throw IoError(path + ": size " + std::to_string(bytes) +
                  " bytes is not a multiple of 16 (float32 x y z reflectance): truncated or not a KITTI .bin");
  if (bytes == 0)
    throw InputError(path + ": holds no points (empty file)");
  std::vector<float> values(bytes / sizeof(float));
  std::ifstream in(path, std::ios::binary);
  if (!in || !in.read(reinterpret_cast<char*>(values.data()), static_cast<std::streamsize>(bytes)))
    throw IoError(path + ": cannot read");
  const std::size_t n = bytes / kBytesPerPoint;
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZI>>();
  cloud->resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const float* v = &values[4 * k];
    for (int c = 0; c < 4; ++c)
      if (!std::isfinite(v[c]))
        throw InputError(path + ": point " + std::to_string(k) + " has a non-finite value");
    auto& p = cloud->points[k];
    p.x = v[0]; p.y = v[1]; p.z = v[2]; p.intensity = v[3];
  }
  cloud->width = static_cast<std::uint32_t>(n);
  cloud->height = 1;
  cloud->is_dense = true;
  return cloud;
}

namespace
{
/// A sweep's usable points (finite, far enough from the axis) in firing order, with their
/// azimuth and elevation (degrees).
struct SweepAngles
{
  std::vector<std::size_t> usable; ///< index into the sweep
  std::vector<double> azimuth, elevation;
};

/// Step 1: the usable points and their angles; counts the others as skipped.
SweepAngles
usableAngles(const pcl::PointCloud<pcl::PointXYZI>& sweep, const VelodyneOrganizerOptions& options,
             OrganizedVelodyne& result, const std::string& name)
{
  SweepAngles a;
  a.usable.reserve(sweep.size());
  for (std::size_t k = 0; k < sweep.size(); ++k) {
    const auto& p = sweep.points[k];
    const double horizontal = std::hypot(double(p.x), double(p.y));
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z) ||
        horizontal < options.min_horizontal_range) {
      ++result.skipped_points;
      continue;
    }
    a.usable.push_back(k);
    a.azimuth.push_back(std::atan2(double(p.y), double(p.x)) * kRadToDeg);
    a.elevation.push_back(std::atan2(double(p.z), horizontal) * kRadToDeg);
  }
  if (a.usable.empty())
    throw InputError(name + ": no point with a usable azimuth");
  return a;
}

/// Step 2: the turning direction, the sign most small steps between consecutive points agree
/// on (sets result.clockwise); returns the phase, which grows along the firing order within a
/// ring.
std::vector<double>
firingPhase(const std::vector<double>& azimuth, OrganizedVelodyne& result)
{
  const std::size_t n = azimuth.size();
  std::size_t ccw_steps = 0, cw_steps = 0;
  for (std::size_t i = 1; i < n; ++i) {
    const double d = wrap180(azimuth[i] - azimuth[i - 1]);
    if (std::abs(d) < 10.0)
      (d > 0.0 ? ccw_steps : cw_steps) += 1;
  }
  result.clockwise = cw_steps > ccw_steps;
  const double turn_sign = result.clockwise ? -1.0 : 1.0;
  std::vector<double> phase(n);
  for (std::size_t i = 0; i < n; ++i)
    phase[i] = turn_sign * azimuth[i];
  return phase;
}

/// Step 3: rings from the wrap-around: the phase is measured from a fixed cut, the phase of the
/// sweep's first point (where KITTI cuts its sweeps); a ring ends where that phase falls back by
/// more than the threshold. Until a ring has turned half way, a point up to 90° behind the cut
/// counts as slightly negative, so jitter around the cut is no full turn. (A fixed cut, not each
/// ring's own first point: per-ring references would drift.) Returns each ring's first point
/// and, last, the point count; throws InputError unless there are options.rings rings.
std::vector<std::size_t>
splitRings(const std::vector<double>& phase, const VelodyneOrganizerOptions& options, OrganizedVelodyne& result,
           const std::string& name)
{
  const std::size_t n = phase.size();
  const double cut = phase[0];
  auto phaseFromCut = [&](std::size_t i) { return wrap360(phase[i] - cut); };
  std::vector<std::size_t> ring_start{0};
  double progress = 0.0;  // largest phase reached in the current ring
  for (std::size_t i = 1; i < n; ++i) {
    double rel = phaseFromCut(i);
    if (progress < 180.0 && rel > 270.0)
      rel -= 360.0;
    if (rel < progress - options.wrap_threshold_deg) {
      ring_start.push_back(i);
      progress = rel;
    } else {
      progress = std::max(progress, rel);
    }
  }
  // The last ring running a little past the cut looks like one more ring: give it back.
  if (ring_start.size() > 1) {
    bool overrun = true;
    for (std::size_t i = ring_start.back(); i < n && overrun; ++i)
      overrun = phaseFromCut(i) <= options.boundary_search_deg;
    if (overrun) {
      result.boundary_corrections += n - ring_start.back();
      ring_start.pop_back();
    }
  }
  const std::size_t rings = ring_start.size();
  if (rings != static_cast<std::size_t>(options.rings))
    throw InputError(name + ": found " + std::to_string(rings) + " rings in the point order, expected " +
                     std::to_string(options.rings));
  ring_start.push_back(n);  // sentinel
  return ring_start;
}

/// The median elevation of each ring.
std::vector<double>
ringElevations(const std::vector<double>& elevation, const std::vector<std::size_t>& ring_start)
{
  std::vector<double> ring_elevation(ring_start.size() - 1);
  for (std::size_t r = 0; r < ring_elevation.size(); ++r)
    ring_elevation[r] = median(std::vector<double>(elevation.begin() + ring_start[r], elevation.begin() + ring_start[r + 1]));
  return ring_elevation;
}

/// Step 4: the elevation check at each boundary. Lasers do not start their revolution exactly
/// at the cut: one that starts a little before it has its first points counted to the previous
/// ring, and a ring that ends a little past it has its last points counted to the next. Near
/// the cut, points move to the neighbouring ring whose elevation they match better.
void
refineRingBoundaries(std::vector<std::size_t>& ring_start, const std::vector<double>& phase,
                     const std::vector<double>& elevation, const VelodyneOrganizerOptions& options,
                     OrganizedVelodyne& result)
{
  const std::size_t rings = ring_start.size() - 1;
  if (rings <= 1)
    return;
  const double cut = phase[0];
  const std::vector<double> ring_elevation = ringElevations(elevation, ring_start);
  auto closerTo = [&](std::size_t i, std::size_t ring, std::size_t other) {
    return std::abs(elevation[i] - ring_elevation[ring]) < std::abs(elevation[i] - ring_elevation[other]);
  };
  for (std::size_t r = 0; r + 1 < rings; ++r) {
    const std::size_t detected = ring_start[r + 1];
    std::size_t s = detected;
    while (s - 1 > ring_start[r] && wrap360(cut - phase[s - 1]) <= options.boundary_search_deg &&
           closerTo(s - 1, r + 1, r)) {
      --s;  // the next ring's first points, fired just before the cut
      ++result.boundary_corrections;
    }
    if (s == detected)
      while (s + 1 < ring_start[r + 2] && wrap360(phase[s] - cut) <= options.boundary_search_deg &&
             closerTo(s, r, r + 1)) {
        ++s;  // this ring's last points, fired just past the cut
        ++result.boundary_corrections;
      }
    ring_start[r + 1] = s;
  }
}

/// Step 5: rows, the rings sorted by median elevation (row 0 = lowest); fills
/// result.ring_elevation_deg and returns each ring's row.
std::vector<int>
rowsByElevation(const std::vector<double>& elevation, const std::vector<std::size_t>& ring_start,
                OrganizedVelodyne& result)
{
  const std::vector<double> ring_elevation = ringElevations(elevation, ring_start);
  const std::size_t rings = ring_elevation.size();
  std::vector<std::size_t> ring_by_height(rings);
  std::iota(ring_by_height.begin(), ring_by_height.end(), 0);
  std::stable_sort(ring_by_height.begin(), ring_by_height.end(),
                   [&](std::size_t a, std::size_t b) { return ring_elevation[a] < ring_elevation[b]; });
  std::vector<int> row_of_ring(rings);
  result.ring_elevation_deg.resize(rings);
  for (std::size_t row = 0; row < rings; ++row) {
    row_of_ring[ring_by_height[row]] = static_cast<int>(row);
    result.ring_elevation_deg[row] = ring_elevation[ring_by_height[row]];
  }
  return row_of_ring;
}

/// Step 6: columns, azimuth bins; a taken bin sends the point to the neighbour its azimuth is
/// nearer, and a point whose two bins are taken stays unplaced. Fills result.cloud.
void
placeInColumns(const pcl::PointCloud<pcl::PointXYZI>& sweep, const SweepAngles& a,
               const std::vector<std::size_t>& ring_start, const std::vector<int>& row_of_ring,
               const VelodyneOrganizerOptions& options, OrganizedVelodyne& result)
{
  const std::size_t rings = row_of_ring.size();
  const std::size_t width = static_cast<std::size_t>(options.azimuth_bins);
  const std::size_t height = rings;
  pcl::PointXYZ nan_point;
  nan_point.x = nan_point.y = nan_point.z = std::numeric_limits<float>::quiet_NaN();
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>(width, height, nan_point);
  std::vector<bool> occupied(width * height, false);
  const long bins = options.azimuth_bins;
  for (std::size_t r = 0; r < rings; ++r) {
    const std::size_t row = static_cast<std::size_t>(row_of_ring[r]);
    for (std::size_t i = ring_start[r]; i < ring_start[r + 1]; ++i) {
      const double bin_position = (a.azimuth[i] + 180.0) / 360.0 * static_cast<double>(bins);
      const long own = static_cast<long>(std::floor(bin_position)) % bins;
      const long neighbour = (bin_position - std::floor(bin_position) >= 0.5 ? own + 1 : own - 1 + bins) % bins;
      long column = own;
      if (occupied[row * width + own]) {
        column = neighbour;
        if (occupied[row * width + neighbour]) {
          ++result.unplaced_points;
          continue;
        }
        ++result.neighbour_bin_points;
      }
      const std::size_t cell = row * width + static_cast<std::size_t>(column);
      occupied[cell] = true;
      const auto& p = sweep.points[a.usable[i]];
      cloud->points[cell].x = p.x;
      cloud->points[cell].y = p.y;
      cloud->points[cell].z = p.z;
      result.row_of_point[a.usable[i]] = static_cast<int>(row);
      result.column_of_point[a.usable[i]] = static_cast<int>(column);
      ++result.valid_points;
    }
  }
  cloud->is_dense = result.valid_points == width * height;
  result.cloud = cloud;
}
} // namespace

OrganizedVelodyne
organizeVelodyne(const pcl::PointCloud<pcl::PointXYZI>& sweep, const VelodyneOrganizerOptions& options,
                 const std::string& name)
{
  if (sweep.empty())
    throw InputError(name + ": holds no points");
  if (options.rings < 1 || options.azimuth_bins < 1 || !(options.wrap_threshold_deg > 0.0) ||
      options.wrap_threshold_deg >= 360.0 || options.boundary_search_deg < 0.0)
    throw InputError(name + ": invalid organizer options (rings, azimuth_bins >= 1, 0 < wrap threshold < 360)");
  OrganizedVelodyne result;
  result.row_of_point.assign(sweep.size(), -1);
  result.column_of_point.assign(sweep.size(), -1);
  const SweepAngles angles = usableAngles(sweep, options, result, name);
  const std::vector<double> phase = firingPhase(angles.azimuth, result);
  std::vector<std::size_t> ring_start = splitRings(phase, options, result, name);
  refineRingBoundaries(ring_start, phase, angles.elevation, options, result);
  const std::vector<int> row_of_ring = rowsByElevation(angles.elevation, ring_start, result);
  placeInColumns(sweep, angles, ring_start, row_of_ring, options, result);
  return result;
}

PoseList
readKittiPoses(const std::string& path)
{
  std::error_code ec;
  if (fs::is_directory(path, ec))
    throw IoError(path + ": is a directory, expected a pose file");
  std::ifstream in(path);
  if (!in)
    throw IoError(path + ": cannot open pose file");
  PoseList poses;
  std::string line;
  int index = 0;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#')
      continue;
    std::istringstream fields(line);
    Eigen::Matrix<double, 3, 4> m;
    std::string extra;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c)
        if (!(fields >> m(r, c)))
          throw InputError(path + ":" + std::to_string(line_no) +
                           ": expected 12 numbers (row-major 3x4 matrix [R | t])");
    if (fields >> extra)
      throw InputError(path + ":" + std::to_string(line_no) + ": more than 12 numbers");
    poses.emplace_back(index++, rigidFrom3x4(m, path + ":" + std::to_string(line_no)));
  }
  if (in.bad())
    throw IoError(path + ": read error");
  return poses;
}

Eigen::Isometry3d
readKittiVelodyneToCamera(const std::string& calib_path)
{
  std::error_code ec;
  if (fs::is_directory(calib_path, ec))
    throw IoError(calib_path + ": is a directory, expected a KITTI calib.txt");
  std::ifstream in(calib_path);
  if (!in)
    throw IoError(calib_path + ": cannot open calibration file");
  std::string line;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    const auto colon = line.find(':');
    if (colon == std::string::npos)
      continue;
    const auto first = line.find_first_not_of(" \t");
    const std::string key = line.substr(first, colon - first);
    if (key != "Tr" && key != "Tr_velo_to_cam")
      continue;
    const std::string where = calib_path + ":" + std::to_string(line_no);
    std::istringstream fields(line.substr(colon + 1));
    Eigen::Matrix<double, 3, 4> m;
    if (!read3x4(fields, m))
      throw InputError(where + ": " + key + " needs 12 numbers (row-major 3x4 [R | t], Velodyne -> cam0)");
    return rigidFrom3x4(m, where);
  }
  if (in.bad())
    throw IoError(calib_path + ": read error");
  throw InputError(calib_path + ": no 'Tr:' line (Velodyne -> cam0 calibration)");
}

PoseList
cameraPosesToVelodyne(const PoseList& camera_poses, const Eigen::Isometry3d& velodyne_to_camera)
{
  const Eigen::Isometry3d camera_to_velodyne = velodyne_to_camera.inverse();
  PoseList velodyne_poses;
  velodyne_poses.reserve(camera_poses.size());
  for (const auto& [index, camera_pose] : camera_poses)
    velodyne_poses.emplace_back(index, camera_to_velodyne * camera_pose * velodyne_to_camera);
  return velodyne_poses;
}
} // namespace pcl_semantic
