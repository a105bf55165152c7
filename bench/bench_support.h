#pragma once
/// \file bench_support.h
/// What every benchmark program needs, once: timing (the library's Stopwatch), medians (the
/// library's median), means, number formatting, the machine (CPU model, load average,
/// threads), JSON string escaping (the library's jsonString), the relative pose error of a
/// registration against ground truth, the points every registration gets, a markdown table
/// and writing an output file whole.

#include <pcl_semantic/common/median.h>
#include <pcl_semantic/common/point_types.h>
#include <pcl_semantic/common/stopwatch.h>
#include <pcl_semantic/io/detail/json_writer.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace pcl_semantic
{
namespace bench
{
/// Fastest of `repeat` runs of f (ms): the run least disturbed by other work on the machine.
template <typename F>
double
fastestMs(int repeat, F&& f)
{
  double best = 1e300;
  for (int r = 0; r < repeat; ++r) {
    const Stopwatch watch;
    f();
    const double ms = watch.elapsedMs();
    best = ms < best ? ms : best;
  }
  return best;
}

/// Mean (0 for an empty list).
double
mean(const std::vector<double>& values);
/// Largest value (0 for an empty list).
double
maxOf(const std::vector<double>& values);

/// `value` with `digits` digits after the point ("%.*f").
std::string
fmt(double value, int digits);

/// Appends printf-style formatted text to `out` (for outputs built as a string, then printed
/// and written as a file).
void
appendf(std::string& out, const char* format, ...) __attribute__((format(printf, 2, 3)));

/// The CPU's model name from /proc/cpuinfo ("unknown" if absent).
std::string
cpuModel();
/// The 1, 5 and 15 minute load averages, "a b c".
std::string
loadAverage();
/// The 1 minute load average alone.
double
loadAverage1();
/// OpenMP's default thread count (1 without OpenMP).
int
threadCount();
/// One line about the machine for a table's header: cores, CPU, OpenMP threads, PCL,
/// compiler, and the load average now (other engineers' builds share the machine).
std::string
machineLine();
/// Waits (up to `max_seconds`) for the 1 minute load average to fall below `threshold`, so a
/// run starts on a machine as quiet as it gets; returns the load average it started at.
double
waitForQuiet(double threshold, double max_seconds);

/// Rotation angle of a (nearly) orthonormal matrix in degrees, precise for small angles
/// (acos of the trace loses everything below ~0.03° in float).
double
angleDeg(const Eigen::Matrix3d& rotation);

/// Error of an estimated relative pose against the true one.
struct PoseError
{
  double translation_cm = 0.0;
  double rotation_deg = 0.0;
};
/// The error truth⁻¹ · estimate, in cm and degrees.
PoseError
relativePoseError(const Eigen::Matrix4f& estimate, const Eigen::Isometry3d& truth);

/// The points every method of a registration bench matches: finite and not artefacts (robot,
/// scanner mount), as an unorganized dense cloud.
pcl::PointCloud<PointXYZSemantic>::Ptr
withoutArtefacts(const pcl::PointCloud<PointXYZSemantic>& labelled);
/// The same points without labels, for the peers.
pcl::PointCloud<pcl::PointXYZ>::Ptr
toXyz(const pcl::PointCloud<PointXYZSemantic>& labelled);

/// A markdown table: column headers with their alignment, then rows of cells.
class MarkdownTable
{
public:
  /// `align`: one letter per column, 'l' (left) or 'r' (right); missing letters mean 'l'.
  MarkdownTable(std::vector<std::string> headers, std::string align = "");
  /// A row; missing cells are left empty, extra cells are an error (std::logic_error).
  void
  addRow(std::vector<std::string> cells);
  std::size_t
  rows() const { return rows_.size(); }
  /// The table, header and separator lines included, each line ending in '\n'.
  std::string
  str() const;

private:
  std::vector<std::string> headers_;
  std::string align_;
  std::vector<std::vector<std::string>> rows_;
};

/// Writes `text` to `path` whole (a temporary file renamed onto it); throws IoError.
void
writeText(const std::string& path, const std::string& text);
} // namespace bench
} // namespace pcl_semantic
