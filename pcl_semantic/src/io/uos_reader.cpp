#include <pcl_semantic/io/uos_reader.h>
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/common/median.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

namespace fs = std::filesystem;

namespace pcl_semantic
{
namespace
{
constexpr double kRadToDeg = 180.0 / M_PI;
constexpr double kCentimetre = 0.01;

/// C of the header: 3DTK axes (x right, y up, z forward) -> project axes (x forward, y left, z up).
Eigen::Matrix3d
uosToProjectAxes()
{
  Eigen::Matrix3d c;
  c << 0, 0, 1,
      -1, 0, 0,
       0, 1, 0;
  return c;
}

void
requireRegularFile(const std::string& path)
{
  std::error_code ec;
  if (!fs::exists(path, ec))
    throw IoError(path + ": no such file");
  if (fs::is_directory(path, ec))
    throw IoError(path + ": is a directory, expected a file");
  if (!fs::is_regular_file(path, ec))
    throw IoError(path + ": not a regular file");
}

std::string
readWholeFile(const std::string& path)
{
  requireRegularFile(path);
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw IoError(path + ": cannot open");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad())
    throw IoError(path + ": read error");
  return buffer.str();
}

bool
isBlank(char c) { return c == ' ' || c == '\t' || c == '\r'; }

/// Parses "x y z" from [begin, end); false if the line is not exactly three finite numbers.
bool
parseXyz(const char* begin, const char* end, double xyz[3])
{
  const char* p = begin;
  for (int k = 0; k < 3; ++k) {
    while (p < end && isBlank(*p))
      ++p;
    if (p < end && *p == '+')  // from_chars rejects a leading '+', text writers may emit it
      ++p;
    const auto [next, ec] = std::from_chars(p, end, xyz[k]);
    if (ec != std::errc() || !std::isfinite(xyz[k]))
      return false;
    p = next;
    if (p < end && !isBlank(*p))
      return false;  // "1.5x" or "1,5"
  }
  while (p < end && isBlank(*p))
    ++p;
  return p == end;
}

/// The angles the layout recovery works with (3DTK frame, degrees).
struct FanAngles
{
  std::vector<double> fan_deg;    ///< angle from 3DTK +x in the fan plane (NaN at the origin)
  std::vector<double> pitch_deg;  ///< pitch of the fan plane about 3DTK x (NaN near that axis)
  double step = 0.0;              ///< angular step between fan indices
};

FanAngles
fanAngles(const std::vector<Eigen::Vector3d>& raw)
{
  const std::size_t n = raw.size();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  FanAngles angles;
  angles.fan_deg.assign(n, nan);
  angles.pitch_deg.assign(n, nan);
  std::vector<double> increments;
  increments.reserve(n);
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d& p = raw[k];
    const double off_axis = std::hypot(p.y(), p.z());
    const double range = p.norm();
    if (range <= 0.0)
      continue;  // (0,0,0): no direction, cannot be placed
    angles.fan_deg[k] = std::atan2(off_axis, p.x()) * kRadToDeg;
    if (off_axis > 0.2 * range)  // pitch is ill-defined close to the pitch axis
      angles.pitch_deg[k] = std::atan2(p.y(), p.z()) * kRadToDeg;
    if (k > 0 && angles.fan_deg[k] > angles.fan_deg[k - 1])
      increments.push_back(angles.fan_deg[k] - angles.fan_deg[k - 1]);
  }
  if (increments.empty())
    return angles;  // step 0: no fan to recover a layout from
  // Within a line the fan angle advances by one step; line breaks fall back and are not counted.
  const double coarse_step = median(increments);
  std::vector<double> step_estimates;
  for (std::size_t k = 0; k < n; ++k) {
    const double index = std::round(angles.fan_deg[k] / coarse_step);
    if (index >= 10)  // far from 0 so the rounding error of the angle does not matter
      step_estimates.push_back(angles.fan_deg[k] / index);
  }
  angles.step = step_estimates.empty() ? coarse_step : median(step_estimates);
  return angles;
}

/// The raw lines and fan indices recovered from the point order (DESIGN.md's layout).
struct RecoveredLayout
{
  std::vector<std::size_t> line_of;  ///< raw line of each point
  std::vector<long> index_of;        ///< fan index of each point (-1: not placeable)
  std::vector<std::size_t> line_lengths;
  std::size_t lines = 0, width = 0;
  bool top_down = false;
};

/// Splits the points into raw lines (the fan angle falls back or the pitch jumps) and assigns
/// each its fan index round(fan angle / step).
RecoveredLayout
recoverLayout(const FanAngles& angles, const UosReadOptions& options)
{
  const std::size_t n = angles.fan_deg.size();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  RecoveredLayout layout;
  layout.line_of.assign(n, 0);
  layout.index_of.assign(n, -1);
  std::size_t line = 0, line_start = 0;
  long max_index = -1;
  double last_fan = nan, last_pitch = nan;
  for (std::size_t k = 0; k < n; ++k) {
    const double fan = angles.fan_deg[k], pitch = angles.pitch_deg[k];
    if (std::isnan(fan)) {
      layout.line_of[k] = line;
      continue;
    }
    const bool fan_fell_back = !std::isnan(last_fan) && fan <= last_fan - 0.5 * angles.step;
    const bool pitch_jumped = !std::isnan(last_pitch) && !std::isnan(pitch) &&
                              std::abs(pitch - last_pitch) > options.pitch_break_deg;
    if (fan_fell_back || pitch_jumped) {
      layout.line_lengths.push_back(k - line_start);
      line_start = k;
      ++line;
      last_pitch = nan;
    }
    layout.line_of[k] = line;
    layout.index_of[k] = std::lround(fan / angles.step);
    max_index = std::max(max_index, layout.index_of[k]);
    last_fan = fan;
    if (!std::isnan(pitch))
      last_pitch = pitch;
  }
  layout.line_lengths.push_back(n - line_start);
  layout.lines = line + 1;
  layout.width = options.points_per_line > 0 ? static_cast<std::size_t>(options.points_per_line)
                                             : static_cast<std::size_t>(max_index + 1);
  // Row 0 must be the lowest beam: if the scanner nodded from high to low, the last raw line
  // is the lowest and the rows run in reverse line order.
  std::vector<std::vector<double>> pitch_of_line(2);
  for (std::size_t k = 0; k < n; ++k)
    if (!std::isnan(angles.pitch_deg[k]) && (layout.line_of[k] == 0 || layout.line_of[k] == layout.lines - 1))
      pitch_of_line[layout.line_of[k] == 0 ? 0 : 1].push_back(angles.pitch_deg[k]);
  layout.top_down = layout.lines > 1 && !pitch_of_line[0].empty() && !pitch_of_line[1].empty() &&
                    median(pitch_of_line[0]) > median(pitch_of_line[1]);
  return layout;
}

/// Points that land on a cell of their own (the others collide or fall outside the grid).
std::size_t
countPlaceable(const RecoveredLayout& layout)
{
  std::vector<bool> occupied(layout.lines * layout.width, false);
  std::size_t placed = 0;
  for (std::size_t k = 0; k < layout.index_of.size(); ++k) {
    const long index = layout.index_of[k];
    if (index < 0 || static_cast<std::size_t>(index) >= layout.width)
      continue;
    const std::size_t cell = layout.line_of[k] * layout.width + static_cast<std::size_t>(index);
    if (!occupied[cell]) {
      occupied[cell] = true;
      ++placed;
    }
  }
  return placed;
}

/// Why the recovered grid cannot be the scan's layout (one line for the user), or "" if it can.
std::string
layoutProblem(const RecoveredLayout& layout, std::size_t n, double step, const UosReadOptions& options)
{
  const std::size_t cells = layout.width * layout.lines;
  const std::string grid = std::to_string(layout.lines) + " lines x " + std::to_string(layout.width) +
                           " points per line for " + std::to_string(n) + " points, fan step " +
                           std::to_string(step) + " deg";
  // A grid far larger than the points means the fan step came out wrong (corrupt or unusual
  // file); decided before allocating anything of its size (PCL counts width·height in 32 bits).
  if (cells > 64 * n + 4096 || cells > std::numeric_limits<std::uint32_t>::max())
    return "no scan grid fits (" + grid + ")";
  const std::size_t placed = countPlaceable(layout);
  const double fill = static_cast<double>(placed) / static_cast<double>(cells);
  const double lost = 1.0 - static_cast<double>(placed) / static_cast<double>(n);
  if (fill < options.min_fill_ratio || lost > options.max_unplaced_ratio)
    return "no scan grid fits (" + grid + ": " + std::to_string(static_cast<int>(std::lround(100 * fill))) +
           " % of the cells filled, " + std::to_string(static_cast<int>(std::lround(100 * lost))) +
           " % of the points collide)";
  return "";
}

pcl::PointXYZ
toPclPoint(const Eigen::Vector3d& point_cm)
{
  const Eigen::Vector3d q = uosPointToProjectFrame(point_cm);
  return pcl::PointXYZ(static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z()));
}

/// The organized cloud: column = fan index, row = raw line (lowest pitch first); NaN where
/// nothing landed or the point is a no-return.
void
fillOrganized(const std::vector<Eigen::Vector3d>& raw, const RecoveredLayout& layout,
              const UosReadOptions& options, UosScan& result)
{
  const std::size_t width = layout.width, height = layout.lines;
  pcl::PointXYZ nan_point;
  nan_point.x = nan_point.y = nan_point.z = std::numeric_limits<float>::quiet_NaN();
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>(width, height, nan_point);
  std::vector<bool> occupied(width * height, false);
  for (std::size_t k = 0; k < raw.size(); ++k) {
    const bool max_range = raw[k].norm() >= options.max_range_cm;
    if (max_range)
      ++result.max_range_points;
    const long index = layout.index_of[k];
    if (index < 0 || static_cast<std::size_t>(index) >= width) {
      ++result.unplaced_points;
      continue;
    }
    const std::size_t row = layout.top_down ? height - 1 - layout.line_of[k] : layout.line_of[k];
    const std::size_t cell = row * width + static_cast<std::size_t>(index);
    if (occupied[cell]) {
      ++result.unplaced_points;
      continue;
    }
    occupied[cell] = true;
    if (!max_range)  // no return: the cell stays NaN
      cloud->points[cell] = toPclPoint(raw[k]);
  }
  cloud->is_dense = std::all_of(cloud->points.begin(), cloud->points.end(),
                                [](const pcl::PointXYZ& p) { return std::isfinite(p.x); });
  result.cloud = cloud;
}

/// The unorganized cloud: every point with a return, in file order. No-returns are dropped
/// (counted in max_range_points), and so are points at (0,0,0), which have no direction.
void
fillUnorganized(const std::vector<Eigen::Vector3d>& raw, const UosReadOptions& options, UosScan& result)
{
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->points.reserve(raw.size());
  for (const Eigen::Vector3d& p : raw) {
    const double range = p.norm();
    if (range >= options.max_range_cm)
      ++result.max_range_points;
    else if (range <= 0.0)
      ++result.unplaced_points;
    else
      cloud->points.push_back(toPclPoint(p));
  }
  cloud->width = static_cast<std::uint32_t>(cloud->points.size());
  cloud->height = 1;
  cloud->is_dense = true;
  result.cloud = cloud;
}

} // namespace

std::vector<Eigen::Vector3d>
readUosPoints(const std::string& path)
{
  const std::string text = readWholeFile(path);
  std::vector<Eigen::Vector3d> raw;
  raw.reserve(text.size() / 24);
  std::size_t line_no = 0;
  for (std::size_t pos = 0; pos < text.size();) {
    std::size_t eol = text.find('\n', pos);
    if (eol == std::string::npos)
      eol = text.size();
    ++line_no;
    const char* begin = text.data() + pos;
    const char* end = text.data() + eol;
    pos = eol + 1;
    if (std::all_of(begin, end, isBlank))
      continue;
    double xyz[3];
    if (!parseXyz(begin, end, xyz))
      throw InputError(path + ":" + std::to_string(line_no) + ": expected 'x y z' (three numbers), got '" +
                       std::string(begin, std::min<std::size_t>(end - begin, 60)) + "'");
    raw.emplace_back(xyz[0], xyz[1], xyz[2]);
  }
  if (raw.empty())
    throw InputError(path + ": holds no points (empty .3d file)");
  return raw;
}

UosScan
readUosScan(const std::string& path, const UosReadOptions& options)
{
  const std::vector<Eigen::Vector3d> raw = readUosPoints(path);
  const FanAngles angles = fanAngles(raw);
  UosScan result;
  result.raw_points = raw.size();
  result.fan_step_deg = angles.step;
  RecoveredLayout layout;
  if (angles.step > 0.0) {
    layout = recoverLayout(angles, options);
    result.layout_note = layoutProblem(layout, raw.size(), angles.step, options);
  } else {
    result.layout_note = "no two consecutive points along a fan, so no scan lines";
  }
  result.organized = result.layout_note.empty();
  if (result.organized) {
    result.line_lengths = std::move(layout.line_lengths);
    result.lines_top_down = layout.top_down;
    fillOrganized(raw, layout, options, result);
  } else {
    fillUnorganized(raw, options, result);
  }
  return result;
}

Eigen::Isometry3d
uosEulerToMatrix(const Eigen::Vector3d& position_cm, const Eigen::Vector3d& angles_rad)
{
  // globals.icc EulerToMatrix4 writes the column-major matrix of R = Rx(θx) Ry(θy) Rz(θz):
  //   col 0 = ( cy cz,  sx sy cz + cx sz, -cx sy cz + sx sz)
  //   col 1 = (-cy sz, -sx sy sz + cx cz,  cx sy sz + sx cz)
  //   col 2 = ( sy,    -sx cy,             cx cy)
  const double sx = std::sin(angles_rad.x()), cx = std::cos(angles_rad.x());
  const double sy = std::sin(angles_rad.y()), cy = std::cos(angles_rad.y());
  const double sz = std::sin(angles_rad.z()), cz = std::cos(angles_rad.z());
  Eigen::Matrix3d r;
  r.col(0) << cy * cz, sx * sy * cz + cx * sz, -cx * sy * cz + sx * sz;
  r.col(1) << -cy * sz, -sx * sy * sz + cx * cz, cx * sy * sz + sx * cz;
  r.col(2) << sy, -sx * cy, cx * cy;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = r;
  pose.translation() = position_cm;  // p_world = R p_local + t (transform3)
  return pose;
}

Eigen::Vector3d
uosPointToProjectFrame(const Eigen::Vector3d& point_cm)
{
  return kCentimetre * (uosToProjectAxes() * point_cm);
}

Eigen::Isometry3d
uosPoseToProjectFrame(const Eigen::Isometry3d& pose_uos)
{
  // p_ours = s C p, so p_world_ours = s C (R p + t) = (C R C^T) p_ours + s C t.
  const Eigen::Matrix3d c = uosToProjectAxes();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = c * pose_uos.linear() * c.transpose();
  pose.translation() = kCentimetre * (c * pose_uos.translation());
  return pose;
}

Eigen::Isometry3d
readUosPose(const std::string& path)
{
  std::istringstream in(readWholeFile(path));
  double values[6];
  for (double& v : values) {
    std::string token;
    if (!(in >> token))
      throw InputError(path + ": expected 6 numbers (x y z in cm, then θx θy θz in degrees)");
    const char* begin = token.data() + (token[0] == '+' ? 1 : 0);
    const auto [end, ec] = std::from_chars(begin, token.data() + token.size(), v);
    if (ec != std::errc() || end != token.data() + token.size() || !std::isfinite(v))
      throw InputError(path + ": '" + token + "' is not a finite number");
  }
  std::string extra;
  if (in >> extra)
    throw InputError(path + ": more than 6 numbers (x y z, θx θy θz expected)");
  const Eigen::Vector3d position_cm(values[0], values[1], values[2]);
  const Eigen::Vector3d angles_rad =
      Eigen::Vector3d(values[3], values[4], values[5]) * (M_PI / 180.0);  // helper.cc: rad(deg)
  return uosPoseToProjectFrame(uosEulerToMatrix(position_cm, angles_rad));
}
} // namespace pcl_semantic
