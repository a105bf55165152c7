#pragma once
/// \file uos_reader.h
/// Reader for 3DTK "uos" scans (scanNNN.3d + scanNNN.pose), converted to the project frame.
///
/// 3DTK frame: centimetres, LEFT-handed, x right, y up, z forward.
/// Project frame: metres, right-handed, z up. The conversion used everywhere here is
///
///     ours.x =  their.z / 100   (forward)
///     ours.y = -their.x / 100   (left)
///     ours.z =  their.y / 100   (up)
///
/// i.e. p_ours = s C p_their with s = 0.01 and C = [0 0 1; -1 0 0; 0 1 0] (det C = -1, which
/// turns the left-handed frame into a right-handed one).
///
/// Poses: a .pose file holds "x y z" (cm) and "θx θy θz" (degrees). 3DTK (readPoseHelper in
/// src/scanio/helper.cc) converts the angles to radians and builds the matrix with
/// EulerToMatrix4 (include/slam6d/globals.icc): R = Rx(θx) Ry(θy) Rz(θz), and a point maps
/// to the world as p_world = R p_local + t (transform3). In the project frame this becomes
///
///     R_ours = C R C^T,  t_ours = s C t
///
/// (C is improper, so each elementary rotation keeps its axis image but flips its angle:
/// R_ours = Ry(θx) Rz(-θy) Rx(-θz) in project axes).
///
/// Organized layout produced by readUosScan(), DESIGN.md's (width = profiles, height = points
/// per profile, row 0 = the lowest beam), so no later step needs to be told about 3DTK: the
/// samples come from a pitching ("nodding") 2D scanner. Each raw 2D scan line is a horizontal
/// 180° fan at one pitch; successive lines pitch further. A fixed fan index j sees one vertical
/// profile across the raw lines, so fan index j (0 = 3DTK +x = our -y, i.e. right; the middle =
/// forward) becomes column j, and raw line i becomes row i, lowest pitch first (if the scanner
/// nodded from high to low, the lines are taken in reverse: UosScan::lines_top_down). So width =
/// points per line (360 for the 3DTK samples), height = raw lines (226); cloud.at(j, i).
/// Row 0 of the samples looks 48.7° down (the floor about 0.4 m below the scanner), the top row
/// 67.6° up towards the ceiling. Columns near j = 0 and j = width-1 lie on the pitch axis
/// (left/right) and degenerate to almost a single point. Points on the robot itself (ranges of
/// about 10 cm) are kept as points, not removed.
///
/// Scans without a recoverable layout (Hannover1: a yawing scanner whose files drop the
/// missing returns, so no grid fits the point order) are read unorganized instead: height 1,
/// every return in file order (UosScan::organized, UosScan::layout_note). Such sets may give
/// their points in a frame whose origin is not the scanner; uos_sensor.h finds where it sits.
///
/// (Version 0.2.0 and earlier made the raw lines the columns, so the classifier needed
/// --profile-axis rows for 3DTK scans.)

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>
#include <cstddef>
#include <string>
#include <vector>

namespace pcl_semantic
{
/// Parameters of readUosScan().
struct UosReadOptions
{
  /// Points at or beyond this range (3DTK units, cm) are the scanner's "no return" value and
  /// become NaN. The samples store no-returns at 3275.9-3276.7 cm (32767 mm, the largest
  /// 16-bit range); the closest genuine returns are below 3240 cm.
  double max_range_cm = 3275.0;
  /// Points per raw line (columns of the result); 0 = from the data (largest fan index seen + 1).
  int points_per_line = 0;
  /// A change of the fan plane's pitch larger than this (degrees) between consecutive points
  /// also starts a new raw line (catches a line that ends early followed by one that starts
  /// late). Successive lines of the samples differ by about 0.52°, points of one line by <1e-3°.
  double pitch_break_deg = 0.1;
  /// The recovered grid is the scan's layout only if at least this share of its cells holds a
  /// point of its own (returns and no-returns alike) and at most max_unplaced_ratio of the
  /// points collide or fall outside it; otherwise the scan is read unorganized. From the data:
  /// the 3DTK samples fill 100 % of their 360 x 226 grid with no collision; Hannover1, which
  /// drops its missing returns and turns vertical fans about the vertical axis, recovers grids
  /// of 4-18 million cells for 14-22 thousand points (< 0.2 % filled). A quarter still keeps a
  /// scan of many short lines organized (half-empty grids are real: lines cut short), while a
  /// grid that loses over 5 % of the points to collisions would drop them silently, where the
  /// unorganized cloud keeps every return.
  double min_fill_ratio = 0.25;
  double max_unplaced_ratio = 0.05;
};

/// One 3DTK scan read, organized where its layout is recoverable.
struct UosScan
{
  /// Project frame, metres. Organized: NaN = no return. Unorganized (organized = false):
  /// height 1, every point with a return in file order, no-returns dropped.
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud;
  bool organized = true;                      ///< false: no scan grid fits the points
  std::string layout_note;                    ///< why unorganized, one line for the user ("" if organized)
  std::size_t raw_points = 0;                 ///< points in the .3d file
  std::size_t max_range_points = 0;           ///< no-return points (now NaN in the cloud)
  std::size_t unplaced_points = 0;            ///< organized: fell on an occupied or out-of-range cell;
                                              ///< unorganized: at (0,0,0), without direction
  std::vector<std::size_t> line_lengths;      ///< raw points of each detected raw line, file order (organized)
  bool lines_top_down = false;                ///< raw lines ran from high to low pitch: row 0 = last line
  double fan_step_deg = 0.0;                  ///< angular step between fan indices, from the data (0: none)
};

/// The points of a .3d file as written: 3DTK frame and units (cm), file order. Throws IoError
/// (missing file, a directory, unreadable) or InputError (non-numeric or truncated line, naming
/// file and line; empty file).
std::vector<Eigen::Vector3d>
readUosPoints(const std::string& path);

/// Reads a 3DTK .3d file and recovers the organized layout from the point order: a raw line
/// ends where the fan angle (angle from 3DTK's +x axis, 0..180°) falls back or the pitch of
/// the fan plane jumps; each point goes to column round(fan angle / fan step) of its line's row;
/// short lines are padded with NaN. Where no grid fits (UosReadOptions: too large for the
/// points, too empty, or too many collisions, e.g. a scan that drops its missing returns, or a
/// yawing scanner whose fans are not 3DTK's), the scan is returned unorganized instead, with
/// organized = false and the reason in layout_note; no scan is refused for its point count.
/// Throws as readUosPoints().
UosScan
readUosScan(const std::string& path, const UosReadOptions& options = UosReadOptions());

/// 3DTK's EulerToMatrix4: the pose in 3DTK's own frame and units (cm, radians).
Eigen::Isometry3d
uosEulerToMatrix(const Eigen::Vector3d& position_cm, const Eigen::Vector3d& angles_rad);

/// A 3DTK point (cm, left-handed, y up) in the project frame (m, right-handed, z up).
Eigen::Vector3d
uosPointToProjectFrame(const Eigen::Vector3d& point_cm);

/// A 3DTK pose (as from uosEulerToMatrix) in the project frame: C R C^T, s C t.
Eigen::Isometry3d
uosPoseToProjectFrame(const Eigen::Isometry3d& pose_uos);

/// Reads a 3DTK .pose file and returns the pose of the scan in the project frame.
/// Throws IoError (missing, a directory) or InputError (not six finite numbers).
Eigen::Isometry3d
readUosPose(const std::string& path);
} // namespace pcl_semantic
