// pcl_semantic_map: a sequence directory in, a registered, labelled 3D map out.
#include <tool_support/command_line.h>
#include <tool_support/settings.h>
#include <pcl_semantic/common/stopwatch.h>
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/common/median.h>
#include <pcl_semantic/filters/elevation_offset.h>
#include <pcl_semantic/io/detail/atomic_file.h>
#include <pcl_semantic/io/detail/json_writer.h>
#include <pcl_semantic/mapping/scan_mapper.h>
#include <tool_support/classify_scan.h>
#include <pcl_semantic/registration/paper_preset.h>
#include <pcl_semantic/io/sequence_io.h>
#include <pcl_semantic/visualization/projection_image.h>
#include <pcl_semantic/mapping/trajectory_error.h>
#include <pcl_semantic/mapping/map_quality.h>
#include <pcl_semantic/visualization/floor_band_image.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <iterator>
#include <memory>
#include <sstream>

using namespace pcl_semantic;
namespace fs = std::filesystem;

namespace
{
const char* kUsage =
    "usage: pcl_semantic_map SEQDIR --out OUTDIR [options]\n"
    "  SEQDIR: scan000.pcd ... (PointXYZ, organized or not) [+ odometry.txt] [+ groundtruth.txt];\n"
    "          without odometry.txt each pose is predicted (constant velocity) and d_max starts\n"
    "          at 3 sigma of the prediction errors so far (KISS-ICP; at most the scan's\n"
    "          median range), halving to the metric's last d_max (0.25 m; point to point 0.05 m);\n"
    "          a doubtful step is registered again from the other predictions (report.json:\n"
    "          attempts)\n"
    "  --out OUTDIR          where poses.txt, map.pcd, floorplan.png, map_top.png, map_side.png,\n"
    "                        floor_band.png (side view of the floor, 20x exaggerated) and\n"
    "                        report.json (with the settings in effect) go; written together: an\n"
    "                        older set there is replaced as a whole, and a directory holding\n"
    "                        other files is refused\n"
    "  --config FILE         settings file: 'key = value' lines, '#' comments (keys below; README,\n"
    "                        Settings files); defaults < --paper < FILE < flags\n"
    "  --metascan            register each scan against all registered scans (default: previous)\n"
    "  --reduce VOXEL        label-preserving reduction with this voxel size in m (default 0: all points)\n"
    "  --metric point-to-plane|point-to-point   the ICP's error metric (default point-to-plane,\n"
    "                        d_max 0:0.3,5:0.25, the first step point to point; point-to-point:\n"
    "                        the paper's 0:0.15,15:0.05, no back-face culling, raw metascan;\n"
    "                        --paper: point-to-point)\n"
    "  --no-semantic         one kd-tree of all points instead of the forest\n"
    "  --paper               the paper's method exactly (ScanMapper::Options::paper and the\n"
    "                        paper's gradient rule): approximate forest (or tree, --no-semantic)\n"
    "                        with approximate answers, 0.15 m for 15 iterations then 0.05 m, no\n"
    "                        acceleration, no early drop, SVD, the whole metascan\n"
    "                        of every point; the settings file's keys still apply, but not\n"
    "                        another search or metric\n"
    "  --no-loop-closing     do not look for revisited places (key loop_closing; default: a scan\n"
    "                        within the drift radius of an older one, 5 % of the path between\n"
    "                        them, 2-10 m, at least 10 scans back, is registered against it by\n"
    "                        ICP; accepted loops over 5 cm open and the steps make a pose graph\n"
    "                        (Ceres), kept only if the pairs' overlap is not worse; --paper: off)\n"
    "  --global              also pcl::registration::LUM on the scans' own pairs afterwards\n"
    "                        (the scans within 10 of each other), loop or not\n"
    "  --robot-box XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX   the robot's box in the sensor frame (m): its\n"
    "                        points are labelled artefact (self-hits)\n"
    "  --quiet               no progress bar\n"
    "settings file keys (besides paper, metric, semantic, metascan, reduce, global, robot_box,\n"
    "as the flags above; booleans true|false):\n"
    "  search = approximate|exact   nearest neighbours (default approximate: the paper's\n"
    "                        approximate answers, through a cache per point; exact: with\n"
    "                        backtracking, for comparison)\n"
    "  max_iterations = N    ICP iteration cap (default 50)\n"
    "  schedule = ITER:METRES,...   d_max steps where odometry gives the guess (default the\n"
    "                        metric's: point to plane 0:0.3,5:0.25, point to point and --paper\n"
    "                        0:0.15,15:0.05, the paper's)\n"
    "  metascan_voxel = M    the metascan as a voxel map: per M-metre voxel and label the\n"
    "                        centroid of the points registered into it (default 0.05; 0: every\n"
    "                        point, as the paper; --paper: 0)\n"
    "  whole_metascan = true register against the whole metascan (default: only its part within\n"
    "                        the new scan's reach: the scan's box at its predicted pose grown by\n"
    "                        the first d_max + 0.5 m; --paper: whole)\n"
    "  metascan_anchor = false   keep the metascan's pose as it is (default: only if within the\n"
    "                        guess schedule's first d_max of the step registered pairwise, else\n"
    "                        that step refined on the metascan, else the pairwise step; --paper:\n"
    "                        false)\n"
    "  raw_metascan = true   with all points, the metascan takes the matched points as they are\n"
    "                        (default: their ranges median-filtered along each profile; --paper\n"
    "                        and point-to-point: as they are)\n"
    "  back_face_culling = false   register against every target point (default: only the\n"
    "                        surfaces the new scan can see from its predicted pose; --paper and\n"
    "                        point-to-point: every point)\n"
    "  median = true         with all points, the reduction's median filter of the ranges along\n"
    "                        each profile all the same (it always runs with --reduce)\n"
    "  floor_height = M      floor plan height above the floor (default 1.25)\n"
    "  band = M              floor plan half band (default 0.15)\n"
    "  profile_axis = rows|columns   profile layout of the scans (default columns)\n"
    "  learn_self_hits = false   do not learn the self-hit region from the sequence (default:\n"
    "                        learned from up to 16 scans spread over it: what stays fixed in the\n"
    "                        sensor frame while the robot moves, floor and ceiling excepted)\n"
    "  artefacts = false     no self-hit handling at all\n"
    "  elevation_correction = false   leave the scans as given (default: the scanner's\n"
    "                        elevation offset is estimated from the floor's cone in the same\n"
    "                        sample scans and taken out where they agree, at least 0.15 deg;\n"
    "                        --paper: false)\n"
    "  loop_closing = false  as --no-loop-closing\n";

std::atomic<bool> g_interrupted{false};
void onSignal(int) { g_interrupted = true; }

/// The files of one output set (and so the only ones an older OUTDIR may hold to be replaced).
const char* const kOutputs[] = {"poses.txt", "map.pcd", "floorplan.png", "map_top.png", "map_side.png",
                                "floor_band.png", "report.json"};

bool
isMapOutput(const std::string& name)
{
  return std::find(std::begin(kOutputs), std::end(kOutputs), name) != std::end(kOutputs);
}

/// The keys of pcl_semantic_map's settings (settings.h): the shared ones and the map's.
std::vector<SettingKey>
mapSettingKeys()
{
  using T = SettingKey::Type;
  const std::vector<SettingKey> shared = sharedSettingKeys();
  std::vector<SettingKey> keys(shared.begin(), shared.begin() + 4); // paper, metric, semantic, robot_box
  keys.push_back({"metascan", T::Boolean, 0, 0, {}, nullptr, "--metascan", "true", false});
  keys.push_back({"reduce", T::Number, 0, 10, {}, nullptr, "--reduce", "", false});
  keys.push_back({"global", T::Boolean, 0, 0, {}, nullptr, "--global", "true", false});
  keys.push_back({"loop_closing", T::Boolean, 0, 0, {}, nullptr, "--no-loop-closing", "false", true});
  keys.insert(keys.end(), shared.begin() + 4, shared.end()); // search ... artefacts
  keys.push_back({"metascan_voxel", T::Number, 0, 10, {}, nullptr, "", "", true});
  keys.push_back({"whole_metascan", T::Boolean, 0, 0, {}, nullptr, "", "", true});
  keys.push_back({"metascan_anchor", T::Boolean, 0, 0, {}, nullptr, "", "", true});
  keys.push_back({"raw_metascan", T::Boolean, 0, 0, {}, nullptr, "", "", true});
  keys.push_back({"back_face_culling", T::Boolean, 0, 0, {}, nullptr, "", "", true});
  keys.push_back({"median", T::Boolean, 0, 0, {}, nullptr, "", "", false});
  keys.push_back({"floor_height", T::Number, -100, 100, {}, nullptr, "", "", false});
  keys.push_back({"band", T::Number, 0, 100, {}, nullptr, "", "", false});
  keys.push_back({"learn_self_hits", T::Boolean, 0, 0, {}, nullptr, "", "", false});
  keys.push_back({"elevation_correction", T::Boolean, 0, 0, {}, nullptr, "", "", true});
  return keys;
}

/// The flags 0.4.0 moved into the settings file, each with its key.
std::map<std::string, std::string>
mapRemovedFlags()
{
  std::map<std::string, std::string> removed = sharedRemovedFlags();
  removed.merge(movedToSettingsFile({{"--metascan-voxel", "metascan_voxel = M"},
                                     {"--whole-metascan", "whole_metascan = true"},
                                     {"--raw-metascan", "raw_metascan = true"},
                                     {"--no-back-face-culling", "back_face_culling = false"},
                                     {"--median", "median = true"},
                                     {"--floor-height", "floor_height = M"},
                                     {"--band", "band = M"},
                                     {"--no-learn-self-hits", "learn_self_hits = false"}}));
  return removed;
}

/// What the flags and the settings file ask for.
struct MapSettings
{
  std::string out_dir;
  ScanMapper::Options options;
  double floor_height = 1.25, band = 0.15;
  std::string axis;
  SelfHitChoice self_hits;
  bool quiet = false;
  bool paper = false;  ///< also the paper's gradient rule for the classifier
  /// Estimate the scanner's elevation offset from the sample scans and take it out
  /// (ElevationOffset; settings key elevation_correction, default true, --paper false).
  bool elevation_correction = true;
  /// Each key's value in effect, as the settings file spells it (report.json echoes them).
  std::map<std::string, std::string> in_effect;
  std::shared_ptr<const Settings> settings; ///< where each value came from
};

/// ScanMapper's options: defaults < the paper preset < the settings file < the flags.
ScanMapper::Options
mapperOptions(const Settings& s, bool paper)
{
  ScanMapper::Options options =
      paper ? ScanMapper::Options::paper(s.boolean("semantic", true)) : ScanMapper::Options();
  if (s.given("metric")) {
    ErrorMetric metric = ErrorMetric::PointToPlane;
    parseErrorMetric(s.text("metric", ""), metric); // checked when read
    options.setMetric(metric); // and what follows from it: the defaults the other keys may override
  }
  options.icp.semantic = s.boolean("semantic", options.icp.semantic);
  options.metascan = s.boolean("metascan", options.metascan);
  options.voxel_size = s.number("reduce", options.voxel_size);
  options.global_relaxation = s.boolean("global", options.global_relaxation);
  options.loop_closure.enabled = s.boolean("loop_closing", options.loop_closure.enabled);
  if (s.given("search"))
    options.icp.search_mode = searchModeOf(s.text("search", ""));
  options.icp.max_iterations = s.integer("max_iterations", options.icp.max_iterations);
  if (s.given("schedule")) {
    std::vector<DistanceStep> schedule;
    for (const auto& [iteration, metres] : parseDistanceSchedule(s.where("schedule"), s.text("schedule", "")))
      schedule.push_back({iteration, metres});
    try {
      options.icp.schedule = DistanceSchedule(schedule);
    }
    catch (const InputError& e) {
      throw UsageError(s.where("schedule") + ": " + e.what());
    }
  }
  options.local_map.voxel_size = s.number("metascan_voxel", options.local_map.voxel_size);
  options.local_map.crop = !s.boolean("whole_metascan", !options.local_map.crop);
  options.local_map.pairwise_anchor = s.boolean("metascan_anchor", options.local_map.pairwise_anchor);
  options.local_map.median = !s.boolean("raw_metascan", !options.local_map.median);
  options.visibility.cull_back_faces = s.boolean("back_face_culling", options.visibility.cull_back_faces);
  options.median_all_points = s.boolean("median", options.median_all_points);
  return options;
}

MapSettings
parseSettings(const CommandLine& cl)
{
  cl.requirePositional(1, 1);
  const Settings s(mapSettingKeys(), cl);
  MapSettings m;
  m.out_dir = cl.get("--out", "");
  if (m.out_dir.empty())
    throw UsageError("--out OUTDIR is required");
  checkPaperConflicts(s);
  m.paper = s.boolean("paper", false);
  m.options = mapperOptions(s, m.paper);
  m.floor_height = s.number("floor_height", 1.25);
  m.band = s.number("band", 0.15);
  m.elevation_correction = s.boolean("elevation_correction", !m.paper);
  m.axis = s.text("profile_axis", "columns");
  m.self_hits = {s.boolean("artefacts", true), s.text("robot_box", ""), s.boolean("learn_self_hits", true),
                 s.given("artefacts") ? s.quote("artefacts") : std::string()};
  m.quiet = cl.has("--quiet");
  const ScanMapper::Options& o = m.options;
  const auto yes = [](bool b) { return std::string(b ? "true" : "false"); };
  m.in_effect = {{"paper", yes(m.paper)},
                 {"metric", errorMetricName(o.icp.metric)},
                 {"semantic", yes(o.icp.semantic)},
                 {"robot_box", m.self_hits.robot_box.empty() ? "none" : m.self_hits.robot_box},
                 {"metascan", yes(o.metascan)},
                 {"reduce", settingNumber(o.voxel_size)},
                 {"global", yes(o.global_relaxation)},
                 {"loop_closing", yes(o.loop_closure.enabled)},
                 {"search", searchModeName(o.icp.search_mode)},
                 {"max_iterations", std::to_string(o.icp.max_iterations)},
                 {"schedule", scheduleText(o.icp.schedule.steps())},
                 {"profile_axis", m.axis},
                 {"artefacts", yes(m.self_hits.artefacts)},
                 {"metascan_voxel", settingNumber(o.local_map.voxel_size)},
                 {"whole_metascan", yes(!o.local_map.crop)},
                 {"metascan_anchor", yes(o.local_map.pairwise_anchor)},
                 {"raw_metascan", yes(!o.local_map.median)},
                 {"back_face_culling", yes(o.visibility.cull_back_faces)},
                 {"median", yes(o.median_all_points)},
                 {"floor_height", settingNumber(m.floor_height)},
                 {"band", settingNumber(m.band)},
                 {"learn_self_hits", yes(m.self_hits.learn)},
                 {"elevation_correction", yes(m.elevation_correction)}};
  m.settings = std::make_shared<Settings>(s);
  return m;
}

/// One scan's entry of report.json, on one line.
void
writeScanRecord(JsonWriter& json, const ScanMapper::ScanRecord& r, int index, const std::string& file, bool first,
                const std::vector<ScanMapper::Loop>& loops)
{
  int exact_iterations = 0; // search = exact
  for (const auto& it : r.registration.per_iteration)
    exact_iterations += it.exact_search ? 1 : 0;
  json.beginObject(true)
      .member("index", index)
      .member("file", file)
      .member("points", r.points)
      .member("matched_points", r.reduced_points)
      .member("iterations", r.registration.iterations)
      .member("exact_search_iterations", exact_iterations)
      .member("converged", first || r.registration.converged)
      .member("stop_reason", first ? std::string("first scan: anchors the map") : r.registration.stop_reason)
      .member("prediction", ScanMapper::predictionName(r.prediction))
      .member("first_max_distance_m", r.registration.per_iteration.empty() ? 0.0
                                                                           : r.registration.per_iteration.front().max_distance)
      .member("prediction_sigma_m", r.predicted_sigma)
      .member("target_points", r.target_points)
      .member("pairs", r.registration.pairs)
      .member("rms_m", r.registration.rms)
      .member("registration_ms", r.registration.time_ms)
      .member("search_ms", r.registration.search_ms)
      .member("estimation_ms", r.registration.estimation_ms)
      .member("tree_build_ms", r.registration.build_ms)
      .member("classify_ms", r.classify_ms)
      .member("reduce_ms", r.reduce_ms);
  json.member("sensor_origin", std::to_string(r.sensor_origin.x()) + "," + std::to_string(r.sensor_origin.y()) + "," +
                                   std::to_string(r.sensor_origin.z()))
      .member("median_range_m", r.median_range);
  json.key("attempts").beginArray(true);
  for (const auto& a : r.attempts) {
    json.beginObject(true).member("start", a.start).member("first_max_distance_m", a.first_max_distance)
        .member("max_iterations", a.max_iterations).member("iterations", a.registration.iterations)
        .member("converged", a.registration.converged).member("close_share", a.close_share)
        .member("kept", a.kept);
    json.key("doubts").beginArray(true);
    for (const auto& d : a.doubts)
      json.value(d);
    json.endArray().endObject();
  }
  json.endArray();
  // This scan's loop edges (the full loop records: report.json "loops"): the older scans it was
  // registered against as a revisited place, and whether that closed the loop.
  json.key("loops").beginArray(true);
  for (const auto& loop : loops)
    if (loop.candidate.newer == static_cast<std::size_t>(r.index))
      json.beginObject(true).member("older", static_cast<int>(loop.candidate.older))
          .member("accepted", loop.accepted()).member("closed", loop.closes()).endObject();
  json.endArray();
  json.key("warnings").beginArray(true);
  for (const auto& w : r.warnings)
    json.value(w);
  json.endArray().endObject();
}

/// The map's quality without ground truth (map_quality.h): each scan against its predecessor
/// at the final poses, and the final map's floor.
struct MapQuality
{
  std::vector<PairOverlap> pairs;  ///< pairs[i − 1]: scan i against scan i − 1
  FloorThickness floor;
  bool picture = false;            ///< floor_band.png written
  /// Median share within 5 cm and RMS over the measured pairs, the lowest share and its scan.
  double median_share = 0, median_rms = 0, min_share = 0;
  std::size_t min_scan = 0, measured = 0;
  double ms = 0;                   ///< time to measure it all
};

MapQuality
measureMapQuality(const ScanMapper& mapper, const ScanMapper::LabelledCloud& map)
{
  const Stopwatch watch;
  MapQuality q;
  std::vector<const ScanMapper::LabelledCloud*> scans;
  for (std::size_t i = 0; i < mapper.size(); ++i)
    scans.push_back(&mapper.getLabelledScan(i));
  q.pairs = measureConsecutiveOverlaps(scans, mapper.getPoses());
  std::vector<double> shares, rms;
  q.min_share = 1.0;
  for (std::size_t i = 0; i < q.pairs.size(); ++i)
    if (q.pairs[i].available()) {
      shares.push_back(q.pairs[i].share);
      if (q.pairs[i].within)
        rms.push_back(q.pairs[i].rms);
      if (q.pairs[i].share <= q.min_share) {
        q.min_share = q.pairs[i].share;
        q.min_scan = i + 1;
      }
    }
  q.measured = shares.size();
  q.median_share = median(shares);
  q.median_rms = median(rms);
  FloorThicknessOptions options;
  options.keep_samples = true;
  q.floor = measureFloorThickness(map, options);
  q.ms = watch.elapsedMs();
  return q;
}

void
writeQuality(JsonWriter& json, const MapQuality& q, const ScanSequence& seq)
{
  json.key("quality").beginObject()
      .member("overlap_distance_m", kOverlapDistance)
      .member("pairing", "scan i's finite, non-artefact points (full resolution, final poses) against the nearest "
                         "point of the same label in scan i-1 (exact search), as the ICP pairs");
  json.key("pairs").beginArray();
  for (std::size_t i = 0; i < q.pairs.size(); ++i) {
    const PairOverlap& o = q.pairs[i];
    json.beginObject(true).member("scan", fs::path(seq.scan_files[i + 1]).filename().string())
        .member("against", fs::path(seq.scan_files[i]).filename().string())
        .member("points", o.points).member("within", o.within).member("available", o.available());
    if (o.available())
      json.member("share_within", o.share);
    if (o.within)
      json.member("rms_m", o.rms);
    json.endObject();
  }
  json.endArray().member("pairs_measured", q.measured);
  if (q.measured)
    json.member("median_share_within", q.median_share).member("median_rms_m", q.median_rms)
        .member("min_share_within", q.min_share).member("min_share_scan", fs::path(seq.scan_files[q.min_scan]).filename().string());
  const FloorThickness& f = q.floor;
  json.key("floor").beginObject()
      .member("available", f.available())
      .member("statistic", "per cell_size_m x-y cell: a plane fitted to the floor points within 0.10 m of the cell's "
                           "median height (refitted to those within 3 x 1.4826 x MAD); thickness_m = median over "
                           "the cells of the 5-95 % band (95th minus 5th percentile) of the signed distances")
      .member("cell_size_m", f.cell_size)
      .member("floor_points", f.floor_points)
      .member("points", f.points)
      .member("cells", f.cells)
      .member("cells_skipped", f.cells_skipped);
  if (f.available())
    json.member("thickness_m", f.thickness())
        .member("median_cell_rms_m", f.median_cell_rms)
        .member("pooled_rms_m", f.pooled_rms)
        .member("pooled_p05_m", f.pooled_p05)
        .member("pooled_p95_m", f.pooled_p95);
  else
    json.member("why_not", f.why_not);
  if (q.picture)
    json.member("picture", "floor_band.png");
  json.endObject().member("quality_ms", q.ms).endObject();
}

/// The metascan's local map and global relaxation's outcome (ScanMapper::Relaxation).
void
writeMapperSettings(JsonWriter& json, const ScanMapper& mapper)
{
  const ScanMapper::Options& o = mapper.getOptions();
  json.member("metric", errorMetricName(o.icp.metric));
  json.member("elevation_offset_deg", o.elevation_offset * 180.0 / M_PI); // ElevationOffset: 0 = not corrected
  json.key("metascan").beginObject(true).member("enabled", o.metascan).member("crop", o.local_map.crop)
      .member("margin_m", o.local_map.margin).member("voxel_size_m", o.local_map.voxel_size)
      .member("median", o.local_map.median).endObject();
  json.key("visibility").beginObject(true).member("cull_back_faces", o.visibility.cull_back_faces)
      .member("tolerance_m", o.visibility.tolerance).endObject();
  const ScanMapper::Relaxation& r = mapper.getRelaxation();
  json.key("loops").beginArray(true);
  for (const ScanMapper::Loop& loop : mapper.getLoops()) {
    const auto& c = loop.candidate;
    json.beginObject(true).member("older", mapper.getRecords()[c.older].name).member("newer", mapper.getRecords()[c.newer].name)
        .member("distance_m", c.distance).member("search_radius_m", c.radius).member("path_m", c.path)
        .member("first_max_distance_m", loop.first_max_distance).member("correction_m", loop.correction)
        .member("converged", loop.registration.converged).member("iterations", loop.registration.iterations)
        .member("share_within", loop.close_share).member("accepted", loop.accepted()).member("open", loop.open);
    json.key("doubts").beginArray(true);
    for (const auto& d : loop.doubts)
      json.value(d);
    json.endArray().endObject();
  }
  json.endArray();
  json.key("global_relaxation").beginObject(true).member("enabled", o.global_relaxation)
      .member("loop_closure", o.loop_closure.enabled).member("ran", r.ran);
  if (r.ran)
    json.member("kept", r.kept).member("loop_edges", r.loop_edges).member("lum_edges", r.edges)
        .member("check", "per pair (consecutive scans, accepted loops) the share of matching points within 5 cm of a "
                         "same-label point over that share where its own registration put it, averaged "
                         "(retained), then the RMS of the pairs within 5 cm")
        .member("retained_before", r.retained_before).member("retained_after", r.retained_after)
        .member("share_before", r.share_before).member("share_after", r.share_after)
        .member("rms_before_m", r.rms_before).member("rms_after_m", r.rms_after).member("proposed_move_m", r.moved);
  json.endObject();
}

void
writeReport(const std::string& path, const ScanMapper& mapper, const ScanSequence& seq,
            double total_ms, const TrajectoryError* error, const TrajectoryError* odometry_error,
            const MapSettings& settings, const MapQuality& quality)
{
  writeFileAtomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp);
    JsonWriter json(out);
    json.beginObject().member("sequence", seq.directory).member("paper", settings.paper)
        .member("odometry", seq.hasOdometry());
    settings.settings->writeJson(json, settings.in_effect, settings.paper);
    json.key("scans").beginArray();
    const auto& records = mapper.getRecords();
    for (std::size_t i = 0; i < records.size(); ++i)
      writeScanRecord(json, records[i], seq.indices[i], seq.scan_files[i], i == 0, mapper.getLoops());
    json.endArray()
        .member("total_ms", total_ms)
        .member("registration_ms", mapper.getTotalRegistrationMs())
        .member("iterations", mapper.getTotalIterations());
    if (error)
      json.member("ate_m", error->translation_rmse).member("rotation_error_deg", error->rotation_rmse_deg);
    if (odometry_error)
      json.member("odometry_ate_m", odometry_error->translation_rmse)
          .member("odometry_rotation_error_deg", odometry_error->rotation_rmse_deg);
    writeMapperSettings(json, mapper);
    writeQuality(json, quality, seq);
    json.endObject();
    out << "\n";
    return static_cast<bool>(out.flush());
  });
}

/// Registers every scan of the sequence, with a progress bar; false if interrupted.
bool
addScans(ScanMapper& mapper, const ScanSequence& seq, bool quiet)
{
  const std::size_t n = seq.scan_files.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (g_interrupted)
      return false;
    const auto scan = loadScan(seq.scan_files[i]);
    const std::string name = fs::path(seq.scan_files[i]).filename().string();
    const auto& record = seq.hasOdometry() ? mapper.addScan(scan, seq.odometry[i], name) : mapper.addScan(scan, name);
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
  return true;
}

/// Error of the estimated and of the odometry trajectory against ground truth, where known.
struct Accuracy
{
  std::unique_ptr<TrajectoryError> estimated, odometry;
};

/// Writes the whole output set into `dir` (the temporary directory of the run); returns the
/// number of map points.
std::size_t
writeOutputs(const AtomicDirectory& dir, const ScanMapper& mapper, const ScanSequence& seq,
             const MapSettings& settings, double total_ms, const Accuracy& accuracy, MapQuality& quality)
{
  PoseList poses;
  const auto estimated = mapper.getPoses();
  for (std::size_t i = 0; i < estimated.size(); ++i)
    poses.emplace_back(seq.indices[i], estimated[i]);
  const auto map = mapper.buildMap();
  ProjectionImage top(*map);
  top.drawLabelled(*map);
  // Seen from the side: a map that drifts up or down (a tilt error) shows at a glance.
  ProjectionImage side(*map, ProjectionImage::View::Side);
  side.drawLabelled(*map, true);
  ProjectionImage plan(*map);
  plan.drawFloorPlan(*map, ProjectionImage::floorHeight(*map), settings.floor_height, settings.band);
  std::vector<std::pair<double, double>> stops;
  for (const auto& p : estimated)
    stops.emplace_back(p.translation().x(), p.translation().y());
  plan.drawMarkers(stops, {255, 0, 0});

  writeTumPoses(dir.file("poses.txt"), poses);
  saveLabelledScan(dir.file("map.pcd"), *map);
  plan.save(dir.file("floorplan.png"));
  top.save(dir.file("map_top.png"));
  side.save(dir.file("map_side.png"));
  quality = measureMapQuality(mapper, *map);
  if (quality.floor.available()) {
    FloorBandImage(quality.floor).save(dir.file("floor_band.png"));
    quality.picture = true;
  }
  writeReport(dir.file("report.json"), mapper, seq, total_ms, accuracy.estimated.get(), accuracy.odometry.get(),
              settings, quality);
  return map->size();
}

void
printSummary(const ScanMapper& mapper, const MapSettings& settings, std::size_t map_points, double total_ms,
             double moved, const Accuracy& accuracy, const MapQuality& quality)
{
  std::size_t warnings = 0;
  for (const auto& r : mapper.getRecords())
    warnings += r.warnings.size();
  std::cout << std::fixed << std::setprecision(1) << "mapped " << mapper.size() << " scans (" << map_points
            << " points) in " << total_ms << " ms; registration " << mapper.getTotalRegistrationMs() << " ms, "
            << mapper.getTotalIterations() << " iterations; " << warnings << " warning(s)\n";
  std::size_t accepted = 0, closing = 0;
  for (const ScanMapper::Loop& loop : mapper.getLoops()) {
    accepted += loop.accepted();
    closing += loop.closes();
  }
  if (!mapper.getLoops().empty())
    std::cout << "loops: " << mapper.getLoops().size() << " revisited place(s) registered, " << accepted
              << " accepted, " << closing << " of them open (over " << ScanMapper::kLoopOpen * 100
              << " cm off) and closed (report.json: loops)\n";
  const ScanMapper::Relaxation& r = mapper.getRelaxation();
  if (settings.options.global_relaxation || r.ran) {
    std::ostringstream what;
    what << "global relaxation (";
    if (r.loop_edges)
      what << "pose graph of " << r.loop_edges << " loop edge(s)" << (settings.options.global_relaxation ? ", then " : "");
    if (settings.options.global_relaxation)
      what << "LUM";
    what << ")";
    const auto yardsticks = [&] {
      std::ostringstream y;
      y << std::fixed << std::setprecision(3) << "each pair's overlap retained " << r.retained_before << " -> "
        << r.retained_after << std::setprecision(2) << "; within 5 cm " << r.share_before * 100 << " % -> "
        << r.share_after * 100 << " %, RMS " << r.rms_before * 100 << " -> " << r.rms_after * 100 << " cm";
      return y.str();
    };
    if (!r.ran)
      std::cout << what.str() << " not run (fewer than 3 scans)\n";
    else if (r.kept)
      std::cout << what.str() << " moved the poses by " << std::setprecision(3) << moved * 100
                << " cm on average (kept: " << yardsticks() << ")\n";
    else
      std::cout << what.str() << " discarded: it would have made the map worse (" << yardsticks()
                << "); the registered poses are kept\n";
  }
  if (const TrajectoryError* error = accuracy.estimated.get()) {
    std::cout << std::setprecision(2) << "error vs ground truth: " << error->translation_rmse * 100 << " cm, "
              << std::setprecision(3) << error->rotation_rmse_deg << " deg";
    if (accuracy.odometry)
      std::cout << " (odometry alone: " << std::setprecision(2) << accuracy.odometry->translation_rmse * 100
                << " cm, " << std::setprecision(3) << accuracy.odometry->rotation_rmse_deg << " deg)";
    std::cout << "\n";
  }
  std::cout << "quality: ";
  if (quality.measured)
    std::cout << std::setprecision(1) << quality.measured << " scan pair(s), median " << quality.median_share * 100
              << " % of points within 5 cm (lowest " << quality.min_share * 100 << " %, "
              << mapper.getRecords()[quality.min_scan].name << "), RMS " << std::setprecision(2)
              << quality.median_rms * 100 << " cm; ";
  else
    std::cout << "no scan pair; ";
  if (quality.floor.available())
    std::cout << "floor thickness " << std::setprecision(2) << quality.floor.thickness() * 100
              << " cm (5-95 % band, median of " << quality.floor.cells << " 1 m cells; RMS "
              << quality.floor.median_cell_rms * 100 << " cm)\n";
  else
    std::cout << "floor thickness not available (" << quality.floor.why_not << ")\n";
  const fs::path out(settings.out_dir);
  std::cout << "wrote " << (out / "poses.txt").string() << ", map.pcd (pcl_viewer " << (out / "map.pcd").string()
            << "), floorplan.png, map_top.png, map_side.png, " << (quality.picture ? "floor_band.png, " : "")
            << "report.json\n";
}

int
run(const CommandLine& cl)
{
  const MapSettings settings = parseSettings(cl);
  const ScanMapper::Options& options = settings.options;
  const std::string& axis = settings.axis;
  const ScanSequence seq = readSequenceDirectory(cl.positional()[0]);
  if (seq.poses_by_order)
    std::cerr << "pcl_semantic_map: note: " << byOrderNote(seq.directory + "/odometry.txt or groundtruth.txt") << "\n";
  if (!seq.hasOdometry() && seq.scan_files.size() > 1)
    std::cerr << "pcl_semantic_map: note: " << seq.directory << " has no odometry.txt: poses are predicted "
              << "(constant velocity), d_max adapted to the prediction errors\n";
  ScanMapper mapper;
  try {
    mapper.setOptions(options);
  }
  catch (const InputError& e) {
    throw UsageError(e.what());
  }
  if (axis == "rows")
    mapper.classifier().setProfileAxis(GradientClassifier<pcl::PointXYZ>::ProfileAxis::Rows);
  if (settings.paper)
    setPaperPreset(mapper.classifier());
  // Self-hits: the robot box, plus what up to 16 scans spread over the sequence teach; set
  // on the mapper's classifier before any scan is classified. The note is printed once the
  // scans are mapped, so that a bad input still gets its error as the only line.
  // The scanner's elevation offset is estimated from the same sample (ElevationOffset), and
  // taken out of it before the self-hits are learnt from it.
  std::string self_hit_note;
  ElevationOffset::Estimate elevation;
  {
    std::vector<pcl::PointCloud<pcl::PointXYZ>::ConstPtr> sample;
    const std::size_t n = seq.scan_files.size(), step = std::max<std::size_t>(1, (n + 15) / 16);
    const bool learn = settings.self_hits.artefacts && settings.self_hits.learn && n >= 2;
    if (learn || settings.elevation_correction)
      for (std::size_t i = 0; i < n; i += step)
        sample.push_back(loadScan(seq.scan_files[i]));
    ScanMapper::Options corrected = mapper.getOptions();
    if (settings.elevation_correction) {
      elevation = ElevationOffset::estimate(sample);
      corrected.elevation_offset = elevation.offset;
      for (auto& scan : sample) {
        if (elevation.offset == 0.0)
          break; // not corrected: the sample as loaded, no copies
        pcl::PointCloud<pcl::PointXYZ>::Ptr turned(new pcl::PointCloud<pcl::PointXYZ>);
        ElevationOffset::apply(*scan, elevation.offset, *turned);
        scan = turned;
      }
    }
    else
      elevation.note = "not estimated (" + std::string(settings.paper ? "--paper" : "elevation_correction = false") + ")";
    mapper.setOptions(corrected);
    if (!learn)
      sample.clear();
    mapper.classifier().setArtefactRegion(selfHitRegion(settings.self_hits, sample, self_hit_note));
  }
  // All outputs go into a temporary directory beside OUTDIR and replace it together at the
  // end: a failed or interrupted run leaves an older output set as it was.
  AtomicDirectory out(settings.out_dir, isMapOutput);
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  const Stopwatch start;
  if (!addScans(mapper, seq, settings.quiet)) {
    std::cerr << "\npcl_semantic_map: interrupted; no output written\n";
    return 130;
  }
  std::cerr << "pcl_semantic_map: note: self-hits: " << self_hit_note << "\n";
  std::cerr << "pcl_semantic_map: note: scanner elevation offset: " << elevation.note << "\n";
  const double moved = mapper.finish();
  const double total_ms = start.elapsedMs();
  if (g_interrupted) {
    std::cerr << "pcl_semantic_map: interrupted; no output written\n";
    return 130;
  }
  Accuracy accuracy;
  if (!seq.groundtruth.empty() && seq.scan_files.size() >= 2) {
    accuracy.estimated.reset(new TrajectoryError(compareTrajectories(mapper.getPoses(), seq.groundtruth)));
    if (seq.hasOdometry())
      accuracy.odometry.reset(new TrajectoryError(compareTrajectories(seq.odometry, seq.groundtruth)));
  }
  std::size_t map_points = 0;
  MapQuality quality;
  try {
    map_points = writeOutputs(out, mapper, seq, settings, total_ms, accuracy, quality);
  }
  catch (const IoError& e) {
    throw IoError(out.inTargetTerms(e.what())); // name OUTDIR/map.pcd, not the temporary
  }
  out.commit();
  printSummary(mapper, settings, map_points, total_ms, moved, accuracy, quality);
  return 0;
}
} // namespace

int
main(int argc, char** argv)
{
  const std::vector<SettingKey> keys = mapSettingKeys();
  return runTool("pcl_semantic_map", kUsage, run, argc, argv, settingSwitches(keys, {"--quiet"}),
                 settingOptions(keys, {"--out"}), mapRemovedFlags());
}
