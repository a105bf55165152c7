/// pcl_semantic_convert: turns raw scans into a sequence directory (see sequence_io.h).
///
///   pcl_semantic_convert --format {3dtk,profiles,kitti} IN OUT [--poses FILE]
///
/// IN:  3dtk     a directory of scanNNN.3d files, each with its scanNNN.pose
///      profiles a .pcd file or a directory of .pcd files, unorganized in raw profile order
///      kitti    a KITTI Velodyne .bin file or a directory of them
/// OUT: a directory that receives scan000.pcd, scan001.pcd, ... (organized pcl::PointXYZ, metres,
///      sensor frame) and odometry.txt (TUM). Scans are numbered from 0 in the sorted input order
///      (natural order of the names: scan2 before scan10).
/// Poses: --poses FILE gives one pose per scan (pose of the scan's sensor frame in the map frame),
///      either TUM lines "index tx ty tz qx qy qz qw" (index = output scan number; when the first
///      column is a timestamp, not an index, line k = scan k, and a note says so) or KITTI lines of
///      12 numbers (row-major 3x4 [R|t], line k = scan k; Velodyne frame, so convert KITTI's camera
///      ground truth with the calibration first). Without it: the converted .pose files for 3dtk,
///      identity poses otherwise.
/// Nothing is left behind on error: every file is written atomically and the files of a failed
/// run are removed again.

#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/io/kitti_reader.h>
#include <pcl_semantic/io/profile_organizer.h>
#include <pcl_semantic/io/sequence_io.h>
#include <pcl_semantic/io/tum_pose_file.h>
#include <pcl_semantic/io/uos_reader.h>
#include <tool_support/natural_order.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <numeric>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace pcl_semantic;

namespace
{
const char* const kUsage =
    "usage: pcl_semantic_convert --format {3dtk,profiles,kitti} IN OUT [--poses FILE]\n"
    "  IN   3dtk: directory of scanNNN.3d + scanNNN.pose; profiles: .pcd file or directory of\n"
    "       raw profile-ordered .pcd scans; kitti: Velodyne .bin file or directory of them\n"
    "  OUT  sequence directory to create (scanNNN.pcd + odometry.txt); must not hold a sequence\n"
    "  --poses FILE  TUM ('index tx ty tz qx qy qz qw', or 'timestamp ...': line k = scan k) or KITTI\n"
    "       (12 numbers, 3x4 [R|t], line k = scan k) poses of the sensor frame in the map frame;\n"
    "       default: 3dtk .pose files, else identity. Inputs are taken in natural order (scan2 < scan10)\n";

/// Bad command line: main prints the message and the usage, exits 2.
struct UsageError : std::runtime_error
{
  using std::runtime_error::runtime_error;
};

struct Options
{
  std::string format, input, output;
  std::optional<std::string> poses;
};

Options
parseArguments(int argc, char** argv)
{
  Options options;
  std::vector<std::string> positional;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc)
        throw UsageError(arg + " needs a value");
      return argv[++i];
    };
    if (arg == "--format")
      options.format = value();
    else if (arg == "--poses")
      options.poses = value();
    else if (arg.size() > 1 && arg[0] == '-')
      throw UsageError("unknown option " + arg);
    else
      positional.push_back(arg);
  }
  if (options.format.empty())
    throw UsageError("--format is required");
  if (options.format != "3dtk" && options.format != "profiles" && options.format != "kitti")
    throw UsageError("unknown --format '" + options.format + "' (3dtk, profiles or kitti)");
  if (positional.size() != 2)
    throw UsageError("expected IN and OUT, got " + std::to_string(positional.size()) + " arguments");
  options.input = positional[0];
  options.output = positional[1];
  return options;
}

/// The input files in sorted order: scanNNN.3d by NNN, else files with the extension in natural
/// order of their names.
std::vector<std::string>
listInputs(const std::string& format, const std::string& input)
{
  std::error_code ec;
  if (!fs::exists(input, ec))
    throw IoError(input + ": no such file or directory");
  if (format == "3dtk") {
    if (!fs::is_directory(input, ec))
      throw IoError(input + ": --format 3dtk needs a directory of scanNNN.3d files");
    const std::regex scan_name("scan([0-9]+)\\.3d");
    std::map<long, std::string> by_number;
    for (const auto& entry : fs::directory_iterator(input)) {
      std::smatch m;
      const std::string name = entry.path().filename().string();
      if (std::regex_match(name, m, scan_name))
        by_number[std::stol(m[1])] = entry.path().string();
    }
    std::vector<std::string> files;
    for (const auto& [number, file] : by_number)
      files.push_back(file);
    if (files.empty())
      throw InputError(input + ": no scanNNN.3d files");
    return files;
  }
  const std::string extension = format == "kitti" ? ".bin" : ".pcd";
  if (!fs::is_directory(input, ec))
    return {input};
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(input))
    if (entry.is_regular_file() && entry.path().extension() == extension)
      files.push_back(entry.path().string());
  // Natural order, as a person numbers files: scan2 before scan10.
  std::sort(files.begin(), files.end(), [](const std::string& a, const std::string& b) {
    return naturalLess(fs::path(a).filename().string(), fs::path(b).filename().string());
  });
  if (files.empty())
    throw InputError(input + ": no " + extension + " files");
  return files;
}

/// Reads a TUM or KITTI pose file (told apart by the number of fields of its first pose line)
/// and returns one pose per output scan 0..count-1.
std::vector<Eigen::Isometry3d>
readPoseFile(const std::string& path, std::size_t count)
{
  std::ifstream in(path);
  if (!in)
    throw IoError(path + ": cannot open pose file");
  std::string line;
  std::size_t fields = 0;
  while (std::getline(in, line)) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#')
      continue;
    std::istringstream tokens(line);
    std::string token;
    while (tokens >> token)
      ++fields;
    break;
  }
  if (fields == 8) {
    const TumPoseFile tum = readTumPoseFile(path);
    std::vector<int> scans(count);
    std::iota(scans.begin(), scans.end(), 0);
    auto poses = matchPosesToScans(tum, path, scans);
    if (tum.by_order) // timestamps, not scan numbers: say how they are used
      std::cerr << "pcl_semantic_convert: note: " << byOrderNote(path) << std::endl;
    return poses;
  }
  if (fields != 12)
    throw InputError(path + ": first pose line has " + std::to_string(fields) +
                     " numbers; expected 8 (TUM) or 12 (KITTI 3x4)");
  const PoseList poses = readKittiPoses(path);
  std::map<int, Eigen::Isometry3d> by_index(poses.begin(), poses.end());
  std::vector<Eigen::Isometry3d> result;
  for (std::size_t i = 0; i < count; ++i) {
    const auto it = by_index.find(static_cast<int>(i));
    if (it == by_index.end())
      throw InputError(path + ": no pose for scan " + std::to_string(i) + " (" + std::to_string(count) +
                       " scans to convert)");
    result.push_back(it->second);
  }
  return result;
}

/// One converted scan and what to print about it.
struct Converted
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud;
  std::string note;  ///< format-specific details for the progress line
};

Converted
convertScan(const std::string& format, const std::string& file)
{
  Converted out;
  if (format == "3dtk") {
    const UosScan scan = readUosScan(file);
    out.cloud = scan.cloud;
    out.note = std::to_string(scan.line_lengths.size()) + " raw lines, " + std::to_string(scan.max_range_points) +
               " max-range, " + std::to_string(scan.unplaced_points) + " unplaced";
  } else if (format == "profiles") {
    const auto raw = loadScan(file);
    const OrganizedProfiles organized = organizeProfiles(*raw, ProfileOrganizerOptions(), file);
    out.cloud = organized.cloud;
    out.note = std::to_string(organized.beams.count) + " beams " + std::to_string(organized.beams.top_deg) +
               ".." + std::to_string(organized.beams.elevationOfRowDeg(0)) + " deg, " +
               std::to_string(organized.unplaced_points) + " unplaced";
  } else {
    const auto sweep = readKittiBin(file);
    const OrganizedVelodyne organized = organizeVelodyne(*sweep, VelodyneOrganizerOptions(), file);
    out.cloud = organized.cloud;
    out.note = std::to_string(organized.unplaced_points) + " unplaced, " +
               std::to_string(organized.neighbour_bin_points) + " in a neighbouring bin";
  }
  return out;
}

std::size_t
countValid(const pcl::PointCloud<pcl::PointXYZ>& cloud)
{
  return static_cast<std::size_t>(std::count_if(cloud.points.begin(), cloud.points.end(), [](const auto& p) {
    return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
  }));
}

/// Removes the files of a failed run (and OUT itself if this run created it).
struct OutputGuard
{
  fs::path directory;
  bool created_directory = false;
  std::vector<fs::path> written;
  bool committed = false;
  ~OutputGuard()
  {
    if (committed)
      return;
    std::error_code ec;
    for (const auto& file : written)
      fs::remove(file, ec);
    if (created_directory)
      fs::remove(directory, ec);  // only succeeds if empty
  }
};

int
run(const Options& options)
{
  const std::vector<std::string> inputs = listInputs(options.format, options.input);

  // All poses first, so a bad pose file fails before anything is written.
  std::vector<Eigen::Isometry3d> poses;
  if (options.poses) {
    poses = readPoseFile(*options.poses, inputs.size());
  } else if (options.format == "3dtk") {
    for (const auto& file : inputs)
      poses.push_back(readUosPose(fs::path(file).replace_extension(".pose").string()));
  } else {
    poses.assign(inputs.size(), Eigen::Isometry3d::Identity());
  }

  OutputGuard guard;
  guard.directory = options.output;
  std::error_code ec;
  if (fs::exists(guard.directory, ec)) {
    if (!fs::is_directory(guard.directory, ec))
      throw IoError(options.output + ": exists and is not a directory");
    const std::regex sequence_file("scan[0-9]+\\.pcd|odometry\\.txt");
    for (const auto& entry : fs::directory_iterator(guard.directory))
      if (std::regex_match(entry.path().filename().string(), sequence_file))
        throw IoError(options.output + ": already holds a sequence (" + entry.path().filename().string() +
                      "); choose a new or empty directory");
  } else {
    if (!fs::create_directories(guard.directory, ec))
      throw IoError(options.output + ": cannot create directory (" + ec.message() + ")");
    guard.created_directory = true;
  }

  PoseList odometry;
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const Converted scan = convertScan(options.format, inputs[i]);
    const fs::path target = guard.directory / scanFileName(static_cast<int>(i));
    saveScan(target.string(), *scan.cloud);
    guard.written.push_back(target);
    odometry.emplace_back(static_cast<int>(i), poses[i]);
    std::cout << target.filename().string() << " <- " << inputs[i] << ": " << scan.cloud->width << " x "
              << scan.cloud->height << ", " << countValid(*scan.cloud) << " valid points (" << scan.note << ")"
              << std::endl;
  }
  const fs::path odometry_file = guard.directory / "odometry.txt";
  writeTumPoses(odometry_file.string(), odometry);
  guard.committed = true;
  std::cout << "wrote " << inputs.size() << " scans and " << odometry_file.string() << std::endl;
  return 0;
}
} // namespace

int
main(int argc, char** argv)
{
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]) == "--help" || std::string(argv[i]) == "-h") {
      std::cout << kUsage;
      return 0;
    }
  try {
    return run(parseArguments(argc, argv));
  } catch (const UsageError& e) {
    std::cerr << "pcl_semantic_convert: error: " << e.what() << "\n" << kUsage;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "pcl_semantic_convert: error: " << e.what() << std::endl;
    return 1;
  }
}
