#include <pcl_semantic/io/sequence_io.h>
#include <pcl_semantic/io/detail/atomic_file.h>
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/io/pcd_field_reader.h>
#include <pcl_semantic/io/pcd_header_check.h>

#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>

#include <algorithm>
#include <cmath>
#include <type_traits>
#include <cstdio>
#include <filesystem>
#include <map>
#include <regex>

namespace fs = std::filesystem;

namespace pcl_semantic
{
namespace
{
std::string
indexedName(const char* pattern, int index)
{
  char buf[64];
  std::snprintf(buf, sizeof(buf), pattern, index);
  return buf;
}

/// One pose per scan from a TUM file: by index, or by order for a file with timestamps
/// (`by_order` is then set).
std::vector<Eigen::Isometry3d>
posesForScans(const std::string& path, const std::vector<int>& indices, bool& by_order)
{
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw IoError(path + ": not a regular file");
  const TumPoseFile file = readTumPoseFile(path);
  by_order = by_order || file.by_order;
  return matchPosesToScans(file, path, indices);
}

/// Reads `path` into PCL's untyped cloud, after our own header check (PCL's readHeader trusts
/// the header's sizes). Throws IoError / InputError naming the file.
struct PcdContents
{
  pcl::PCLPointCloud2 blob;
  Eigen::Vector4f origin = Eigen::Vector4f::Zero();           ///< VIEWPOINT translation
  Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity(); ///< VIEWPOINT rotation
};

PcdContents
readPcd(const std::string& path)
{
  std::error_code ec;
  if (!fs::exists(path, ec))
    throw IoError(path + ": no such file");
  if (!fs::is_regular_file(path, ec))
    throw IoError(path + ": not a regular file");
  checkPcdHeader(path);
  pcl::PCDReader reader;
  // PCL prints its own multi-line complaints; our one-line error says it all.
  const auto verbosity = pcl::console::getVerbosityLevel();
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  PcdContents contents;
  pcl::PCLPointCloud2& blob = contents.blob;
  Eigen::Vector4f& origin = contents.origin;
  Eigen::Quaternionf& orientation = contents.orientation;
  int version = 0, type = 0;
  unsigned int offset = 0;
  // PCL may throw (e.g. std::out_of_range on a garbled FIELDS line): a corrupt file too.
  bool header_ok = false, empty = false, ok = false;
  try {
    header_ok = reader.readHeader(path, blob, origin, orientation, version, type, offset) >= 0 &&
                !blob.fields.empty();
    empty = header_ok && std::uint64_t(blob.width) * blob.height == 0;
    ok = header_ok && (empty || reader.read(path, blob, origin, orientation, version) >= 0);
  }
  catch (const std::exception&) {
    ok = empty = false;
  }
  pcl::console::setVerbosityLevel(verbosity);
  if (empty)
    throw InputError(path + ": holds no points");
  if (!ok)
    throw IoError(path + ": not a readable .pcd file (corrupt, truncated or no header)");
  const std::uint64_t points = std::uint64_t(blob.width) * blob.height;
  if (points == 0)
    throw InputError(path + ": holds no points");
  if (blob.point_step == 0 || blob.data.size() < points * blob.point_step)
    throw IoError(path + ": not a readable .pcd file (data shorter than its header says)");
  return contents;
}

template <typename PointT>
typename pcl::PointCloud<PointT>::Ptr
loadPcd(const std::string& path)
{
  const PcdContents contents = readPcd(path);
  const pcl::PCLPointCloud2& blob = contents.blob;
  // Our own conversion, not pcl::fromPCLPointCloud2: that copies sizeof(float) from each
  // matching field whatever the field's declared SIZE (a 1-byte "x" overflowed the buffer), and
  // leaves x/y/z of another type at zero. Every numeric PCD type is converted here.
  const PcdFieldReader x = PcdFieldReader::find(blob, "x", path), y = PcdFieldReader::find(blob, "y", path),
                       z = PcdFieldReader::find(blob, "z", path);
  constexpr bool kLabelled = std::is_same_v<PointT, PointXYZSemantic>;
  PcdFieldReader label;
  if constexpr (kLabelled)
    label = PcdFieldReader::find(blob, "label", path);
  typename pcl::PointCloud<PointT>::Ptr cloud(new pcl::PointCloud<PointT>);
  cloud->resize(std::size_t(blob.width) * blob.height);
  cloud->width = blob.width;
  cloud->height = blob.height;
  cloud->is_dense = false;
  cloud->sensor_origin_ = contents.origin;
  cloud->sensor_orientation_ = contents.orientation;
  for (std::size_t i = 0; i < cloud->size(); ++i) {
    const std::uint8_t* point = blob.data.data() + i * blob.point_step;
    auto& p = (*cloud)[i];
    p.x = static_cast<float>(x.read(point));
    p.y = static_cast<float>(y.read(point));
    p.z = static_cast<float>(z.read(point));
    if constexpr (kLabelled) {
      const double value = label.read(point);
      if (!(value >= 0 && value < 4294967296.0) || value != std::floor(value))
        throw InputError(path + ": point " + std::to_string(i) + " has label " + std::to_string(value) +
                         ", not a whole number >= 0");
      setSemanticLabel(p, static_cast<SemanticLabel>(static_cast<std::uint32_t>(value)));
    }
  }
  return cloud;
}

template <typename PointT>
void
savePcd(const std::string& path, const pcl::PointCloud<PointT>& cloud)
{
  writeFileAtomically(path, [&](const std::string& tmp) {
    return pcl::io::savePCDFileBinary(tmp, cloud) == 0;
  });
}
} // namespace

std::string
scanFileName(int index) { return indexedName("scan%03d.pcd", index); }

std::string
labelFileName(int index) { return indexedName("scan%03d_labels.pcd", index); }

ScanSequence
readSequenceDirectory(const std::string& directory)
{
  std::error_code ec;
  if (!fs::is_directory(directory, ec))
    throw IoError(directory + ": not a directory");
  ScanSequence seq;
  seq.directory = directory;
  const std::regex scan_name("scan([0-9]+)\\.pcd");
  std::map<int, std::string> files;
  for (const auto& entry : fs::directory_iterator(directory, ec)) {
    std::smatch m;
    const std::string name = entry.path().filename().string();
    if (!std::regex_match(name, m, scan_name))
      continue;
    // A scan name that is no scan is an error, not a gap in the sequence.
    std::error_code type_ec;
    if (!entry.is_regular_file(type_ec))
      throw IoError(entry.path().string() + ": not a regular file");
    const std::string digits = m[1].str();
    const std::size_t first = std::min(digits.find_first_not_of('0'), digits.size() - 1);
    if (digits.size() - first > 9) // leading zeros do not count
      throw InputError(entry.path().string() + ": scan index too large");
    const int index = std::stoi(digits.substr(first));
    const auto [at, inserted] = files.emplace(index, entry.path().string());
    if (!inserted)
      throw InputError(directory + ": two scans with index " + std::to_string(index) + ": " +
                       fs::path(at->second).filename().string() + " and " + name);
  }
  if (ec)
    throw IoError(directory + ": cannot be listed: " + ec.message());
  if (files.empty())
    throw InputError(directory + ": no scanNNN.pcd files");
  for (const auto& [index, file] : files) {
    seq.indices.push_back(index);
    seq.scan_files.push_back(file);
  }
  // Both pose files are optional: without odometry the mapper predicts the poses.
  const std::string odometry = (fs::path(directory) / "odometry.txt").string();
  if (fs::exists(odometry, ec))
    seq.odometry = posesForScans(odometry, seq.indices, seq.poses_by_order);
  const std::string groundtruth = (fs::path(directory) / "groundtruth.txt").string();
  if (fs::exists(groundtruth, ec))
    seq.groundtruth = posesForScans(groundtruth, seq.indices, seq.poses_by_order);
  return seq;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr
loadScan(const std::string& path) { return loadPcd<pcl::PointXYZ>(path); }

pcl::PointCloud<PointXYZSemantic>::Ptr
loadLabelledScan(const std::string& path) { return loadPcd<PointXYZSemantic>(path); }

void
saveScan(const std::string& path, const pcl::PointCloud<pcl::PointXYZ>& cloud)
{
  savePcd(path, cloud);
}

void
saveLabelledScan(const std::string& path, const pcl::PointCloud<PointXYZSemantic>& cloud)
{
  savePcd(path, cloud);
}
} // namespace pcl_semantic
