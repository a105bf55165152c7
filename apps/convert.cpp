/// pcl_semantic_convert: turns raw scans into a sequence directory (see sequence_io.h).
///
///   pcl_semantic_convert --format {3dtk,profiles,kitti,cloud} IN OUT [--poses FILE] [--sensor X,Y,Z|origin]
///
/// IN:  3dtk     a directory of scanNNN.3d files, each with its scanNNN.pose
///      profiles a .pcd file or a directory of .pcd files, unorganized in raw profile order
///      kitti    a KITTI sequence folder (velodyne/*.bin, calib.txt, poses.txt), or a Velodyne
///               .bin file or a directory of them
///      cloud    a .pcd or .ply file or a directory of them, taken as they are
/// OUT: a directory that receives scan000.pcd, scan001.pcd, ... (pcl::PointXYZ, metres, sensor
///      frame; organized where the scan structure is known), odometry.txt (TUM) where the input
///      has odometry, groundtruth.txt (TUM) where it has ground truth. Scans are numbered from 0
///      in the sorted input order (natural order of the names: scan2 before scan10).
/// Odometry: --poses FILE gives one pose per scan (pose of the scan's sensor frame in the map
///      frame), either TUM lines "index tx ty tz qx qy qz qw" (index = output scan number; when
///      the first column is a timestamp, not an index, line k = scan k, and a note says so) or
///      KITTI lines of 12 numbers (row-major 3x4 [R|t], line k = scan k, sensor frame). Without
///      it: the converted .pose files for 3dtk; no odometry.txt otherwise (no guess is not an
///      identity guess).
/// Ground truth: a KITTI sequence folder's poses.txt (or, in KITTI's dataset layout, the
///      poses/NN.txt beside sequences/NN) holds the left camera's poses P_k; line k belongs to
///      the k-th .bin in sorted order. They are written in the Velodyne frame,
///      T_velo_k = Tr^-1 P_k Tr with Tr (Velodyne -> cam0) from calib.txt.
/// Sensor (3dtk): where the scanner sits in the points' frame becomes every scan's VIEWPOINT
///      (sensor_origin_). Estimated once per folder (uos_sensor.h: the median over up to 16
///      evenly spaced scans of the height from which consecutive beams are one fixed step
///      apart), or --sensor X,Y,Z (metres, project frame), or --sensor origin (0,0,0: the
///      points' origin). Points and poses are not moved, only the viewpoint is set.
/// Nothing is left behind on error: every file is written atomically and the files of a failed
/// run are removed again.

#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/io/kitti_reader.h>
#include <pcl_semantic/io/ply_reader.h>
#include <pcl_semantic/io/profile_organizer.h>
#include <pcl_semantic/io/sequence_io.h>
#include <pcl_semantic/io/tum_pose_file.h>
#include <pcl_semantic/io/uos_reader.h>
#include <pcl_semantic/io/uos_sensor.h>
#include <tool_support/command_line.h>
#include <tool_support/natural_order.h>

#include <algorithm>
#include <cctype>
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
    "usage: pcl_semantic_convert --format {3dtk,profiles,kitti,cloud} IN OUT [--poses FILE]\n"
    "                            [--sensor X,Y,Z|origin]\n"
    "  IN   3dtk: directory of scanNNN.3d + scanNNN.pose (a pitching scanner: written as DESIGN.md's\n"
    "       layout, one column per vertical profile; where no scan grid fits the points, e.g. the\n"
    "       scan drops its missing returns: unorganized, every return, and the reason is printed)\n"
    "       profiles: .pcd file or directory of raw profile-ordered .pcd scans\n"
    "       kitti: KITTI sequence folder (velodyne/*.bin, calib.txt, poses.txt or the dataset's\n"
    "       poses/NN.txt: camera-frame ground truth, line k = k-th .bin), or .bin file(s)\n"
    "       cloud: .pcd (any numeric field type) or .ply (ascii or binary) file, or a directory\n"
    "       of them, written as they are (unorganized stays unorganized, VIEWPOINT kept)\n"
    "  OUT  sequence directory to create: scanNNN.pcd, odometry.txt if the input has odometry,\n"
    "       groundtruth.txt (sensor frame) if it has ground truth; must not hold a sequence\n"
    "  --poses FILE  odometry: TUM ('index tx ty tz qx qy qz qw', or 'timestamp ...': line k = scan k)\n"
    "       or KITTI (12 numbers, 3x4 [R|t], line k = scan k) poses of the sensor frame in the map\n"
    "       frame; default: 3dtk .pose files, else none (no odometry.txt).\n"
    "  --sensor X,Y,Z|origin  3dtk: the scanner's position in the points' frame (metres, project\n"
    "       frame: x forward, y left, z up), written as every scan's VIEWPOINT; origin: (0,0,0).\n"
    "       Default: estimated per folder (the height above the points' origin from which\n"
    "       consecutive beams are one fixed angular step apart, median over up to 16 scans);\n"
    "       (0,0,0) where the evidence is weak. Points and odometry are not moved.\n"
    "  Inputs are taken in natural order (scan2 < scan10).\n";

/// Bad command line: main prints the message and the usage, exits 2.
struct BadCommandLine : std::runtime_error
{
  using std::runtime_error::runtime_error;
};

struct Options
{
  std::string format, input, output;
  std::optional<std::string> poses;
  std::optional<std::string> sensor;  ///< --sensor as given: "origin" or X,Y,Z
  std::optional<Eigen::Vector3f> sensor_position;  ///< --sensor X,Y,Z parsed
};

/// --sensor's X,Y,Z: three comma-separated finite numbers; BadCommandLine naming the flag otherwise.
Eigen::Vector3f
parseSensorPosition(const std::string& text)
{
  try {
    const auto v = pcl_semantic::parseVector3("--sensor", text, "X,Y,Z (metres) or origin");
    return Eigen::Vector3d(v[0], v[1], v[2]).cast<float>();
  }
  catch (const std::runtime_error& e) { // the tools' shared UsageError, as this tool's own
    throw BadCommandLine(e.what());
  }
}

Options
parseArguments(int argc, char** argv)
{
  Options options;
  std::vector<std::string> positional;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc)
        throw BadCommandLine(arg + " needs a value");
      return argv[++i];
    };
    if (arg == "--format")
      options.format = value();
    else if (arg == "--poses")
      options.poses = value();
    else if (arg == "--sensor")
      options.sensor = value();
    else if (arg.size() > 1 && arg[0] == '-')
      throw BadCommandLine("unknown option " + arg);
    else
      positional.push_back(arg);
  }
  if (options.format.empty())
    throw BadCommandLine("--format is required");
  if (options.format != "3dtk" && options.format != "profiles" && options.format != "kitti" &&
      options.format != "cloud")
    throw BadCommandLine("unknown --format '" + options.format + "' (3dtk, profiles, kitti or cloud)");
  if (positional.size() != 2)
    throw BadCommandLine("expected IN and OUT, got " + std::to_string(positional.size()) + " arguments");
  options.input = positional[0];
  options.output = positional[1];
  if (options.sensor && options.format != "3dtk")
    throw BadCommandLine("--sensor applies to --format 3dtk only (the other formats keep their sensor frame)");
  if (options.sensor && *options.sensor != "origin")
    options.sensor_position = parseSensorPosition(*options.sensor);
  return options;
}

/// `name`'s extension in lower case (".PLY" -> ".ply").
std::string
lowerExtension(const fs::path& name)
{
  std::string extension = name.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension;
}

/// The regular files of `directory` with one of `extensions`, in natural order of their names
/// (as a person numbers files: scan2 before scan10).
std::vector<std::string>
listFiles(const fs::path& directory, const std::vector<std::string>& extensions)
{
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(directory))
    if (entry.is_regular_file() &&
        std::find(extensions.begin(), extensions.end(), lowerExtension(entry.path())) != extensions.end())
      files.push_back(entry.path().string());
  std::sort(files.begin(), files.end(), [](const std::string& a, const std::string& b) {
    return naturalLess(fs::path(a).filename().string(), fs::path(b).filename().string());
  });
  return files;
}

/// A KITTI odometry sequence folder: it has a velodyne/ directory of sweeps.
bool
isKittiSequenceFolder(const std::string& input)
{
  std::error_code ec;
  return fs::is_directory(fs::path(input) / "velodyne", ec);
}

/// The input files in sorted order: scanNNN.3d by NNN, else files with the format's
/// extensions in natural order of their names.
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
  const std::vector<std::string> extensions = format == "kitti"   ? std::vector<std::string>{".bin"}
                                              : format == "cloud" ? std::vector<std::string>{".pcd", ".ply"}
                                                                  : std::vector<std::string>{".pcd"};
  if (!fs::is_directory(input, ec)) {
    if (format == "cloud" &&
        std::find(extensions.begin(), extensions.end(), lowerExtension(input)) == extensions.end())
      throw InputError(input + ": --format cloud reads .pcd and .ply files");
    return {input};
  }
  const fs::path directory = format == "kitti" && isKittiSequenceFolder(input) ? fs::path(input) / "velodyne"
                                                                               : fs::path(input);
  const std::vector<std::string> files = listFiles(directory, extensions);
  if (files.empty()) {
    std::string names;
    for (const auto& extension : extensions)
      names += (names.empty() ? "" : " or ") + extension;
    throw InputError(directory.string() + ": no " + names + " files");
  }
  return files;
}

/// Ground truth of a KITTI sequence folder in the Velodyne frame, one pose per sweep, or
/// nothing if the folder has no camera poses. `source` receives a description for the output.
std::optional<std::vector<Eigen::Isometry3d>>
kittiGroundTruth(const std::string& input, std::size_t sweeps, std::string& source)
{
  // KITTI's own dataset layout keeps the ground truth beside the sequences:
  // dataset/sequences/00/velodyne and dataset/poses/00.txt.
  fs::path folder = fs::absolute(input).lexically_normal();
  if (folder.filename().empty())
    folder = folder.parent_path();
  const fs::path beside = fs::path(input) / "poses.txt";
  const fs::path dataset = folder.parent_path().parent_path() / "poses" / (folder.filename().string() + ".txt");
  std::error_code ec;
  const fs::path poses_file = fs::exists(beside, ec) ? beside : fs::exists(dataset, ec) ? dataset : fs::path();
  if (poses_file.empty())
    return std::nullopt;
  const fs::path calib = fs::path(input) / "calib.txt";
  if (!fs::exists(calib, ec))
    throw IoError(calib.string() + ": missing; it holds Tr (Velodyne -> camera), needed to turn " +
                  poses_file.string() + " (camera poses) into sensor poses");
  const PoseList camera_poses = readKittiPoses(poses_file.string());
  if (camera_poses.size() != sweeps)
    throw InputError(poses_file.string() + ": " + std::to_string(camera_poses.size()) + " poses for " +
                     std::to_string(sweeps) + " .bin files in " + (fs::path(input) / "velodyne").string() +
                     " (line k belongs to the k-th .bin in sorted order, so the counts must match)");
  const PoseList velodyne_poses = cameraPosesToVelodyne(camera_poses, readKittiVelodyneToCamera(calib.string()));
  source = poses_file.string() + " (camera poses) with " + calib.string() + "'s Tr";
  std::vector<Eigen::Isometry3d> poses;
  for (const auto& [index, pose] : velodyne_poses)
    poses.push_back(pose);
  return poses;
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
    if (scan.organized)
      out.note = std::to_string(scan.line_lengths.size()) + " raw lines, " + std::to_string(scan.max_range_points) +
                 " max-range, " + std::to_string(scan.unplaced_points) + " unplaced";
    else
      out.note = "unorganized: " + scan.layout_note + "; " + std::to_string(scan.max_range_points) +
                 " max-range dropped";
  } else if (format == "profiles") {
    const auto raw = loadScan(file);
    const OrganizedProfiles organized = organizeProfiles(*raw, ProfileOrganizerOptions(), file);
    out.cloud = organized.cloud;
    out.note = std::to_string(organized.beams.count) + " beams " + std::to_string(organized.beams.top_deg) +
               ".." + std::to_string(organized.beams.elevationOfRowDeg(0)) + " deg, " +
               std::to_string(organized.unplaced_points) + " unplaced";
  } else if (format == "cloud") {
    out.cloud = lowerExtension(file) == ".ply" ? readPlyVertices(file) : loadScan(file);
    out.note = out.cloud->isOrganized() ? "organized, as read" : "unorganized, as read";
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

/// The 3dtk folder's scanner position (project frame, m) per --sensor, else estimated from up
/// to 16 evenly spaced scans (uos_sensor.h); prints which was used.
Eigen::Vector3f
uosSensorPosition(const Options& options, const std::vector<std::string>& inputs)
{
  std::cout << "sensor: ";
  if (options.sensor_position) {
    const Eigen::Vector3f& p = *options.sensor_position;
    std::cout << "given (--sensor) " << p.x() << "," << p.y() << "," << p.z() << " m" << std::endl;
    return p;
  }
  if (options.sensor) {
    std::cout << "origin (--sensor origin): 0,0,0" << std::endl;
    return Eigen::Vector3f::Zero();
  }
  const std::size_t count = std::min<std::size_t>(16, inputs.size());
  std::vector<UosSensorEstimate> estimates;
  for (std::size_t i = 0; i < count; ++i) {
    const std::size_t k = count == 1 ? 0 : (i * (inputs.size() - 1) + (count - 1) / 2) / (count - 1);
    estimates.push_back(estimateUosSensorHeight(readUosPoints(inputs[k])));
  }
  const UosFolderSensor folder = combineUosSensorEstimates(estimates);
  if (!folder.found) {
    std::cout << "origin 0,0,0, not estimated: " << folder.reason << " (give --sensor X,Y,Z)" << std::endl;
    return Eigen::Vector3f::Zero();
  }
  const Eigen::Vector3f p = folder.position.cast<float>();
  std::printf("estimated %.3f,%.3f,%.3f m (median of %zu of %zu scans, %zu profiles; heights within %.1f cm)\n",
              p.x(), p.y(), p.z(), folder.scans_found, folder.scans_examined, folder.profiles, folder.spread_cm);
  std::fflush(stdout);
  return p;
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

  // All poses first, so a bad pose file fails before anything is written. No odometry is
  // written where the input has none: an identity guess could not be told from "no guess".
  std::optional<std::vector<Eigen::Isometry3d>> odometry, groundtruth;
  if (options.poses) {
    odometry = readPoseFile(*options.poses, inputs.size());
  } else if (options.format == "3dtk") {
    odometry.emplace();
    for (const auto& file : inputs)
      odometry->push_back(readUosPose(fs::path(file).replace_extension(".pose").string()));
  }
  std::string groundtruth_source;
  if (options.format == "kitti" && isKittiSequenceFolder(options.input))
    groundtruth = kittiGroundTruth(options.input, inputs.size(), groundtruth_source);

  OutputGuard guard;
  guard.directory = options.output;
  std::error_code ec;
  if (fs::exists(guard.directory, ec)) {
    if (!fs::is_directory(guard.directory, ec))
      throw IoError(options.output + ": exists and is not a directory");
    const std::regex sequence_file("scan[0-9]+\\.pcd|odometry\\.txt|groundtruth\\.txt");
    for (const auto& entry : fs::directory_iterator(guard.directory))
      if (std::regex_match(entry.path().filename().string(), sequence_file))
        throw IoError(options.output + ": already holds a sequence (" + entry.path().filename().string() +
                      "); choose a new or empty directory");
  } else {
    if (!fs::create_directories(guard.directory, ec))
      throw IoError(options.output + ": cannot create directory (" + ec.message() + ")");
    guard.created_directory = true;
  }

  // Only the viewpoint is set: the points and odometry.txt stay in the frame they are given in.
  const std::optional<Eigen::Vector3f> sensor =
      options.format == "3dtk" ? std::optional<Eigen::Vector3f>(uosSensorPosition(options, inputs)) : std::nullopt;
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const Converted scan = convertScan(options.format, inputs[i]);
    if (sensor)
      scan.cloud->sensor_origin_ = Eigen::Vector4f(sensor->x(), sensor->y(), sensor->z(), 0.0f);
    const fs::path target = guard.directory / scanFileName(static_cast<int>(i));
    saveScan(target.string(), *scan.cloud);
    guard.written.push_back(target);
    std::cout << target.filename().string() << " <- " << inputs[i] << ": " << scan.cloud->width << " x "
              << scan.cloud->height << ", " << countValid(*scan.cloud) << " valid points (" << scan.note << ")"
              << std::endl;
  }
  auto writePoses = [&](const std::string& name, const std::vector<Eigen::Isometry3d>& poses) {
    PoseList indexed;
    for (std::size_t i = 0; i < poses.size(); ++i)
      indexed.emplace_back(static_cast<int>(i), poses[i]);
    const fs::path file = guard.directory / name;
    writeTumPoses(file.string(), indexed);
    guard.written.push_back(file);
  };
  if (groundtruth)
    writePoses("groundtruth.txt", *groundtruth);
  if (odometry)
    writePoses("odometry.txt", *odometry);
  guard.committed = true;
  std::cout << "wrote " << inputs.size() << " scans to " << options.output << "; "
            << (odometry ? "odometry.txt" : "no odometry.txt (the input has no odometry)") << "; "
            << (groundtruth ? "groundtruth.txt from " + groundtruth_source : "no groundtruth.txt") << std::endl;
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
  } catch (const BadCommandLine& e) {
    std::cerr << "pcl_semantic_convert: error: " << e.what() << "\n" << kUsage;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "pcl_semantic_convert: error: " << e.what() << std::endl;
    return 1;
  }
}
