// pcl_semantic_map: a sequence directory in, a registered, labelled 3D map out.
#include <tool_support/command_line.h>
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/io/atomic_file.h>
#include <pcl_semantic/mapping/scan_mapper.h>
#include <pcl_semantic/io/sequence_io.h>
#include <pcl_semantic/visualization/projection_image.h>
#include <pcl_semantic/mapping/trajectory_error.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

using namespace pcl_semantic;
namespace fs = std::filesystem;

namespace
{
const char* kUsage =
    "usage: pcl_semantic_map SEQDIR --out OUTDIR [options]\n"
    "  SEQDIR: scan000.pcd ... (organized PointXYZ) + odometry.txt [+ groundtruth.txt]\n"
    "  --out OUTDIR          where poses.txt, map.pcd, floorplan.png, map_top.png, report.json go\n"
    "  --metascan            register each scan against all registered scans (default: previous)\n"
    "  --reduce VOXEL        label-preserving reduction with this voxel size in m (default 0: all points)\n"
    "  --no-semantic         one kd-tree of all points instead of the forest\n"
    "  --exact | --uncached  exact nearest neighbours / approximate without the leaf cache\n"
    "                        (default --cached: the paper's approximate answers, leaf cache)\n"
    "  --refine              after approximate convergence, iterate on with exact search\n"
    "  --global              global relaxation with pcl::registration::LUM afterwards\n"
    "  --schedule LIST     d_max steps ITER:METRES,... (default 0:0.15,15:0.05, the paper's)\n"
    "  --max-iterations N    ICP iteration cap (default 50)\n"
    "  --floor-height M      floor plan height above the floor (default 1.25)\n"
    "  --band M              floor plan half band (default 0.15)\n"
    "  --profile-axis rows|columns   profile layout of the scans (default columns)\n"
    "  --quiet               no progress bar\n";

std::atomic<bool> g_interrupted{false};
void onSignal(int) { g_interrupted = true; }

std::string
jsonString(const std::string& s)
{
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\')
      out += '\\';
    out += c;
  }
  return out + "\"";
}

void
writeReport(const std::string& path, const ScanMapper& mapper, const ScanSequence& seq,
            double total_ms, const TrajectoryError* error, const TrajectoryError* odometry_error)
{
  writeFileAtomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp);
    out << std::setprecision(6) << "{\n  \"sequence\": " << jsonString(seq.directory) << ",\n  \"scans\": [\n";
    const auto& records = mapper.getRecords();
    for (std::size_t i = 0; i < records.size(); ++i) {
      const auto& r = records[i];
      int exact_iterations = 0; // --exact, or the --refine tail
      for (const auto& it : r.registration.per_iteration)
        exact_iterations += it.exact_search ? 1 : 0;
      out << "    {\"index\": " << seq.indices[i] << ", \"file\": " << jsonString(seq.scan_files[i])
          << ", \"points\": " << r.points << ", \"matched_points\": " << r.reduced_points
          << ", \"iterations\": " << r.registration.iterations << ", \"exact_search_iterations\": " << exact_iterations
          << ", \"converged\": " << (i == 0 || r.registration.converged ? "true" : "false")
          << ", \"pairs\": " << r.registration.pairs << ", \"rms_m\": " << r.registration.rms
          << ", \"registration_ms\": " << r.registration.time_ms << ", \"search_ms\": " << r.registration.search_ms
          << ", \"estimation_ms\": " << r.registration.estimation_ms << ", \"tree_build_ms\": " << r.registration.build_ms
          << ", \"classify_ms\": " << r.classify_ms << ", \"reduce_ms\": " << r.reduce_ms
          << ", \"warnings\": [";
      for (std::size_t w = 0; w < r.warnings.size(); ++w)
        out << (w ? ", " : "") << jsonString(r.warnings[w]);
      out << "]}" << (i + 1 < records.size() ? "," : "") << "\n";
    }
    out << "  ],\n  \"total_ms\": " << total_ms << ",\n  \"registration_ms\": " << mapper.getTotalRegistrationMs()
        << ",\n  \"iterations\": " << mapper.getTotalIterations();
    if (error)
      out << ",\n  \"ate_m\": " << error->translation_rmse << ",\n  \"rotation_error_deg\": " << error->rotation_rmse_deg
          << ",\n  \"odometry_ate_m\": " << odometry_error->translation_rmse
          << ",\n  \"odometry_rotation_error_deg\": " << odometry_error->rotation_rmse_deg;
    out << "\n}\n";
    return static_cast<bool>(out.flush());
  });
}

int
run(const CommandLine& cl)
{
  cl.requirePositional(1, 1);
  const std::string out_dir = cl.get("--out", "");
  if (out_dir.empty())
    throw UsageError("--out OUTDIR is required");
  if (int(cl.has("--exact")) + int(cl.has("--cached")) + int(cl.has("--uncached")) > 1)
    throw UsageError("--exact, --cached and --uncached exclude each other");
  ScanMapper::Options options;
  options.metascan = cl.has("--metascan");
  options.semantic = !cl.has("--no-semantic");
  options.voxel_size = cl.getNumber("--reduce", 0.0, 0.0, 10.0);
  options.global_relaxation = cl.has("--global");
  options.max_iterations = cl.getInteger("--max-iterations", 50, 1, 100000);
  if (cl.has("--schedule")) {
    options.schedule.clear();
    for (const auto& [iteration, metres] : parseDistanceSchedule("--schedule", cl.get("--schedule", "")))
      options.schedule.push_back({iteration, metres});
  }
  if (cl.has("--exact"))
    options.search_mode = ScanMapper::Icp::SearchMode::Exact;
  if (cl.has("--uncached"))
    options.search_mode = ScanMapper::Icp::SearchMode::Approximate;
  options.exact_refinement = cl.has("--refine");
  const double floor_height = cl.getNumber("--floor-height", 1.25, -100.0, 100.0);
  const double band = cl.getNumber("--band", 0.15, 0.0, 100.0);
  const std::string axis = cl.get("--profile-axis", "columns");
  if (axis != "columns" && axis != "rows")
    throw UsageError("--profile-axis must be rows or columns, got '" + axis + "'");
  const bool quiet = cl.has("--quiet");

  const ScanSequence seq = readSequenceDirectory(cl.positional()[0]);
  std::error_code ec;
  if (fs::exists(out_dir, ec) && !fs::is_directory(out_dir, ec))
    throw IoError(out_dir + ": exists and is not a directory");
  fs::create_directories(out_dir, ec);
  if (ec)
    throw IoError(out_dir + ": cannot create the output directory: " + ec.message());
  {
    const fs::path probe = fs::path(out_dir) / ".pcl_semantic_write_test";
    std::ofstream test(probe);
    if (!test)
      throw IoError(out_dir + ": output directory is not writable");
    test.close();
    fs::remove(probe, ec);
  }

  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  ScanMapper mapper;
  try {
    mapper.setOptions(options);
  }
  catch (const InputError& e) {
    throw UsageError(e.what());
  }
  if (axis == "rows")
    mapper.classifier().setProfileAxis(GradientClassifier<pcl::PointXYZ>::ProfileAxis::Rows);
  const auto start = std::chrono::steady_clock::now();
  const std::size_t n = seq.scan_files.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (g_interrupted) {
      std::cerr << "\npcl_semantic_map: interrupted; no output written\n";
      return 130;
    }
    const auto scan = loadScan(seq.scan_files[i]);
    const auto& record = mapper.addScan(scan, seq.odometry[i], fs::path(seq.scan_files[i]).filename().string());
    if (!quiet) {
      const int filled = static_cast<int>(30.0 * (i + 1) / n);
      std::cerr << "\r[" << std::string(filled, '#') << std::string(30 - filled, '.') << "] " << (i + 1) << "/" << n
                << "  " << record.name << ": " << record.registration.iterations << " it, "
                << std::fixed << std::setprecision(1) << record.registration.time_ms << " ms   " << std::flush;
    }
    for (const auto& w : record.warnings)
      std::cerr << "\npcl_semantic_map: warning: " << w << "\n";
  }
  if (!quiet)
    std::cerr << "\n";
  const double moved = mapper.finish();
  const double total_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (g_interrupted) {
    std::cerr << "pcl_semantic_map: interrupted; no output written\n";
    return 130;
  }

  // Outputs: each written atomically, so each is complete or absent.
  PoseList poses;
  const auto estimated = mapper.getPoses();
  for (std::size_t i = 0; i < n; ++i)
    poses.emplace_back(seq.indices[i], estimated[i]);
  const auto map = mapper.buildMap();
  ProjectionImage top(*map);
  top.drawLabelled(*map);
  ProjectionImage plan(*map);
  plan.drawFloorPlan(*map, ProjectionImage::floorHeight(*map), floor_height, band);
  std::vector<std::pair<double, double>> stops;
  for (const auto& p : estimated)
    stops.emplace_back(p.translation().x(), p.translation().y());
  plan.drawMarkers(stops, {255, 0, 0});

  std::unique_ptr<TrajectoryError> error, odometry_error;
  if (!seq.groundtruth.empty() && n >= 2) {
    error.reset(new TrajectoryError(compareTrajectories(estimated, seq.groundtruth)));
    odometry_error.reset(new TrajectoryError(compareTrajectories(seq.odometry, seq.groundtruth)));
  }
  const fs::path out(out_dir);
  writeTumPoses((out / "poses.txt").string(), poses);
  saveLabelledScan((out / "map.pcd").string(), *map);
  plan.save((out / "floorplan.png").string());
  top.save((out / "map_top.png").string());
  writeReport((out / "report.json").string(), mapper, seq, total_ms, error.get(), odometry_error.get());

  std::size_t warnings = 0;
  for (const auto& r : mapper.getRecords())
    warnings += r.warnings.size();
  std::cout << std::fixed << std::setprecision(1) << "mapped " << n << " scans (" << map->size()
            << " points) in " << total_ms << " ms; registration " << mapper.getTotalRegistrationMs() << " ms, "
            << mapper.getTotalIterations() << " iterations; " << warnings << " warning(s)\n";
  if (options.global_relaxation)
    std::cout << "global relaxation (LUM) moved the poses by " << std::setprecision(3) << moved * 100 << " cm on average\n";
  if (error)
    std::cout << std::setprecision(2) << "error vs ground truth: " << error->translation_rmse * 100 << " cm, "
              << std::setprecision(3) << error->rotation_rmse_deg << " deg (odometry alone: " << std::setprecision(2)
              << odometry_error->translation_rmse * 100 << " cm, " << std::setprecision(3)
              << odometry_error->rotation_rmse_deg << " deg)\n";
  std::cout << "wrote " << (out / "poses.txt").string() << ", map.pcd (pcl_viewer " << (out / "map.pcd").string()
            << "), floorplan.png, map_top.png, report.json\n";
  return 0;
}
} // namespace

int
main(int argc, char** argv)
{
  return runTool("pcl_semantic_map", kUsage, run, argc, argv,
                 {"--metascan", "--no-semantic", "--exact", "--cached", "--uncached", "--refine", "--global", "--quiet"},
                 {"--out", "--reduce", "--max-iterations", "--floor-height", "--band", "--profile-axis", "--schedule"});
}
