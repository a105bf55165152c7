#include "bench_support.h"

#include <pcl_semantic/io/detail/atomic_file.h>

#include <pcl/pcl_config.h>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <thread>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl_semantic
{
namespace bench
{
double
mean(const std::vector<double>& values)
{
  double sum = 0.0;
  for (const double v : values)
    sum += v;
  return values.empty() ? 0.0 : sum / static_cast<double>(values.size());
}

double
maxOf(const std::vector<double>& values)
{
  return values.empty() ? 0.0 : *std::max_element(values.begin(), values.end());
}

std::string
fmt(double value, int digits)
{
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, value);
  return buf;
}

void
appendf(std::string& out, const char* format, ...)
{
  va_list args;
  va_start(args, format);
  va_list again;
  va_copy(again, args);
  const int n = std::vsnprintf(nullptr, 0, format, args);
  va_end(args);
  if (n > 0) {
    std::vector<char> buf(static_cast<std::size_t>(n) + 1);
    std::vsnprintf(buf.data(), buf.size(), format, again);
    out.append(buf.data(), static_cast<std::size_t>(n));
  }
  va_end(again);
}

std::string
cpuModel()
{
  std::ifstream f("/proc/cpuinfo");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      return colon == std::string::npos ? line : line.substr(colon + 2);
    }
  return "unknown";
}

std::string
loadAverage()
{
  std::ifstream f("/proc/loadavg");
  double a = 0, b = 0, c = 0;
  f >> a >> b >> c;
  return fmt(a, 2) + " " + fmt(b, 2) + " " + fmt(c, 2);
}

double
loadAverage1()
{
  std::ifstream f("/proc/loadavg");
  double a = 0;
  f >> a;
  return a;
}

int
threadCount()
{
#ifdef _OPENMP
  return omp_get_max_threads();
#else
  return 1;
#endif
}

std::string
machineLine()
{
  return "Machine: " + std::to_string(std::thread::hardware_concurrency()) + " cores (nproc), " + cpuModel() +
         ", OpenMP threads " + std::to_string(threadCount()) + ", PCL " + PCL_VERSION_PRETTY + ", compiler " +
         __VERSION__ + ". Load average (1/5/15 min) now " + loadAverage() + ".";
}

double
waitForQuiet(double threshold, double max_seconds)
{
  const Stopwatch watch;
  while (loadAverage1() >= threshold && watch.elapsedMs() < 1e3 * max_seconds)
    std::this_thread::sleep_for(std::chrono::seconds(5));
  return loadAverage1();
}

double
angleDeg(const Eigen::Matrix3d& rotation)
{
  const Eigen::Quaterniond q = Eigen::Quaterniond(rotation).normalized();
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w())) * 180.0 / M_PI;
}

PoseError
relativePoseError(const Eigen::Matrix4f& estimate, const Eigen::Isometry3d& truth)
{
  const Eigen::Isometry3d e(estimate.cast<double>());
  const Eigen::Isometry3d error = truth.inverse() * e;
  return {100.0 * error.translation().norm(), angleDeg(error.linear())};
}

pcl::PointCloud<PointXYZSemantic>::Ptr
withoutArtefacts(const pcl::PointCloud<PointXYZSemantic>& labelled)
{
  pcl::PointCloud<PointXYZSemantic>::Ptr out(new pcl::PointCloud<PointXYZSemantic>);
  out->reserve(labelled.size());
  for (const auto& p : labelled)
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) &&
        p.label != static_cast<std::uint32_t>(SemanticLabel::Artefact))
      out->push_back(p);
  out->width = static_cast<std::uint32_t>(out->size());
  out->height = 1;
  out->is_dense = true;
  return out;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr
toXyz(const pcl::PointCloud<PointXYZSemantic>& labelled)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr out(new pcl::PointCloud<pcl::PointXYZ>);
  out->reserve(labelled.size());
  for (const auto& p : labelled)
    out->push_back(pcl::PointXYZ(p.x, p.y, p.z));
  return out;
}

MarkdownTable::MarkdownTable(std::vector<std::string> headers, std::string align)
  : headers_(std::move(headers)), align_(std::move(align))
{
  align_.resize(headers_.size(), 'l');
}

void
MarkdownTable::addRow(std::vector<std::string> cells)
{
  if (cells.size() > headers_.size())
    throw std::logic_error("MarkdownTable: a row has more cells than the table has columns");
  cells.resize(headers_.size());
  rows_.push_back(std::move(cells));
}

std::string
MarkdownTable::str() const
{
  auto line = [](const std::vector<std::string>& cells) {
    std::string out = "|";
    for (const auto& c : cells)
      out += " " + c + " |";
    return out + "\n";
  };
  std::string out = line(headers_) + "|";
  for (const char a : align_)
    out += a == 'r' ? "---:|" : "---|";
  out += "\n";
  for (const auto& row : rows_)
    out += line(row);
  return out;
}

void
writeText(const std::string& path, const std::string& text)
{
  writeFileAtomically(path, [&](const std::string& tmp) {
    std::ofstream f(tmp);
    f << text;
    return static_cast<bool>(f);
  });
}
} // namespace bench
} // namespace pcl_semantic
