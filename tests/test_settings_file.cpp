// The settings file of pcl_semantic_map and pcl_semantic_register (--config FILE, one parser in
// apps/tool_support/settings.cpp): its format and errors (each naming FILE:LINE, with nothing
// written), the precedence defaults < --paper < settings file < flags, the removed flags'
// messages naming the key that replaces them, the settings in effect in report.json and on
// register's output, and examples/paper.conf giving what --paper gives.
#include <pcl_semantic/io/sequence_io.h>
#include <pcl_semantic/io/tum_pose_file.h>
#include <pcl_semantic/simulation/scan_simulator.h>

#include "test_support.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace pcl_semantic;
using test_support::runTool;
using test_support::slurp;
using test_support::ToolRun;

namespace
{
/// The source tree (the fuzz corpus lives at fuzz/corpus in it).
const fs::path kSourceDir = fs::path(PCL_SEMANTIC_FUZZ_CORPUS_DIR).parent_path().parent_path();

void
writeText(const std::string& path, const std::string& text)
{
  std::ofstream(path) << text;
}

std::string
describe(const ToolRun& r)
{
  return r.command + "\nexit " + std::to_string(r.exit_code) + "\nstdout:\n" + r.out + "\nstderr:\n" + r.err;
}

std::string
firstLine(const std::string& text)
{
  return text.substr(0, text.find('\n'));
}

/// The value of `"key": ` in a JSON text: a string with its quotes, else up to the next ',', '}'
/// or line end ("" if absent).
std::string
jsonValue(const std::string& json, const std::string& key, std::size_t from = 0)
{
  const std::string needle = "\"" + key + "\": ";
  const std::size_t at = json.find(needle, from);
  if (at == std::string::npos)
    return "";
  const std::size_t start = at + needle.size();
  if (json.compare(start, 1, "\"") == 0) // a string: to its closing quote (none of ours holds one)
    return json.substr(start, json.find('"', start + 1) + 1 - start);
  return json.substr(start, json.find_first_of(",}\n", start) - start);
}

/// The text of the report's "settings" object (from its key to the end of "from").
std::string
settingsOf(const std::string& report)
{
  const std::size_t at = report.find("\"settings\": {");
  if (at == std::string::npos)
    return "";
  const std::size_t from = report.find("\"from\": {", at);
  return report.substr(at, report.find('}', from) + 1 - at);
}

class SettingsFile : public ::testing::Test
{
protected:
  void
  SetUp() override
  {
    for (const char* tool : {"register", "map"})
      if (!fs::exists(std::string(PCL_SEMANTIC_BIN_DIR) + "/pcl_semantic_" + tool))
        GTEST_SKIP() << "pcl_semantic_" << tool << " not built";
    // Three corridor scans with odometry, as pcl_semantic_simulate writes them.
    ScanSimulator sim(Scene::byName("corridor"), ScannerModel());
    const auto scans = sim.simulateSequence(3, 7);
    fs::create_directory(dir_ / "seq");
    PoseList odometry;
    for (std::size_t i = 0; i < scans.size(); ++i) {
      saveScan(dir_ / ("seq/" + scanFileName(static_cast<int>(i))), *scans[i].cloud);
      odometry.emplace_back(static_cast<int>(i), scans[i].odometry_pose);
    }
    writeTumPoses(dir_ / "seq/odometry.txt", odometry);
    source_ = dir_ / "seq/scan001.pcd";
    target_ = dir_ / "seq/scan000.pcd";
  }

  ToolRun
  map(std::vector<std::string> args) const
  {
    args.insert(args.begin(), dir_ / "seq");
    args.push_back("--quiet");
    return runTool("map", args, dir_.path.string());
  }
  ToolRun
  registerPair(std::vector<std::string> args) const
  {
    args.insert(args.begin(), {source_, target_});
    return runTool("register", args, dir_.path.string());
  }
  /// A settings file `name` holding `text`; returns its path.
  std::string
  config(const std::string& name, const std::string& text) const
  {
    const std::string path = dir_ / name;
    writeText(path, text);
    return path;
  }
  /// Exit 2, the first line "pcl_semantic_TOOL: " + `starts`, containing `names`, no output.
  void
  expectRefused(const std::string& tool, const ToolRun& r, const std::string& starts, const std::string& names) const
  {
    EXPECT_EQ(r.exit_code, 2) << describe(r);
    const std::string line = firstLine(r.err);
    EXPECT_EQ(line.rfind("pcl_semantic_" + tool + ": " + starts, 0), 0u) << describe(r);
    EXPECT_NE(line.find(names), std::string::npos) << "should name '" << names << "'\n" << describe(r);
    EXPECT_FALSE(fs::exists(dir_ / "out")) << describe(r);
    EXPECT_FALSE(fs::exists(dir_ / "aligned.pcd")) << describe(r);
  }

  test_support::TempDir dir_{"settings_file"};
  std::string source_, target_;
};

TEST_F(SettingsFile, AGoodFileIsReadAndEchoed)
{
  const std::string good = config("good.conf", "# the settings of one run\n"
                                               "\n"
                                               "max_iterations = 7   # a comment after a value\n"
                                               "  metascan_voxel=0.1\n"
                                               "whole_metascan = true\n"
                                               "robot_box = -0.2,-0.2,-0.5,0.2,0.2,0.1\n");
  const ToolRun r = map({"--out", dir_ / "out", "--metascan", "--config", good});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const std::string report = slurp(dir_ / "out/report.json");
  const std::string settings = settingsOf(report);
  ASSERT_FALSE(settings.empty()) << report;
  EXPECT_EQ(jsonValue(settings, "config_file"), "\"" + good + "\"") << settings;
  EXPECT_EQ(jsonValue(settings, "max_iterations"), "7") << settings;
  EXPECT_EQ(jsonValue(settings, "metascan_voxel"), "0.1") << settings;
  EXPECT_EQ(jsonValue(settings, "whole_metascan"), "true") << settings;
  EXPECT_EQ(jsonValue(settings, "metascan"), "true") << settings;
  EXPECT_EQ(jsonValue(settings, "metascan_anchor"), "true") << settings; // the default
  EXPECT_EQ(jsonValue(settings, "robot_box"), "\"-0.2,-0.2,-0.5,0.2,0.2,0.1\"") << settings;
  // Defaults for what the file does not set.
  EXPECT_EQ(jsonValue(settings, "metric"), "\"point-to-plane\"") << settings;
  EXPECT_EQ(jsonValue(settings, "search"), "\"approximate\"") << settings;
  EXPECT_EQ(jsonValue(settings, "schedule"), "\"0:0.3,5:0.25\"") << settings;
  EXPECT_EQ(jsonValue(settings, "floor_height"), "1.25") << settings;
  // Where each came from.
  const std::string from = settings.substr(settings.find("\"from\""));
  EXPECT_EQ(jsonValue(from, "max_iterations"), "\"config\"") << from;
  EXPECT_EQ(jsonValue(from, "metascan"), "\"flag\"") << from;
  EXPECT_EQ(jsonValue(from, "metric"), "\"default\"") << from;
  // And they took effect: the mapper's own record of its options, and the scans' caps.
  EXPECT_NE(report.find("\"voxel_size_m\": 0.1"), std::string::npos) << report;
  EXPECT_NE(report.find("\"crop\": false"), std::string::npos) << report;
  EXPECT_NE(report.find("\"max_iterations\": 7"), std::string::npos) << report;
  EXPECT_NE(r.err.find("self-hits: robot box -0.2,-0.2,-0.5,0.2,0.2,0.1"), std::string::npos) << r.err;

  // Without --config: config_file "", every source a default or a flag.
  ASSERT_EQ(map({"--out", dir_ / "out2"}).exit_code, 0);
  const std::string plain = settingsOf(slurp(dir_ / "out2/report.json"));
  EXPECT_EQ(jsonValue(plain, "config_file"), "\"\"") << plain;
  EXPECT_EQ(plain.find("\"config\""), std::string::npos) << plain;
  EXPECT_EQ(jsonValue(plain, "max_iterations"), "50") << plain;
}

TEST_F(SettingsFile, BadFilesAreRefusedNamingFileAndLine)
{
  struct Case
  {
    std::string text, names;
  };
  const std::vector<Case> cases = {
      {"metric = point-to-point\nbogus = 1\n", ":2: unknown key 'bogus'"},
      {"--exact = true\n", ":1: unknown key '--exact'"},
      {"max_iterations = 10\n# again\nmax_iterations = 20\n", ":3: key 'max_iterations' given twice (first on line 1)"},
      {"max_iterations = 0\n", ":1: max_iterations must lie in [1, 100000], got 0"},
      {"max_iterations = 2.5\n", ":1: max_iterations expects a whole number"},
      {"refine = true\n", ":1: refine: removed in 0.5.0: the exact-search refinement"},
      {"search = fast\n", ":1: search must be approximate or exact, got 'fast'"},
      {"search = cached\n", ":1: search = cached: removed in 0.5.0: the approximate search"},
      {"\n\nschedule = 0:0.3,5\n", ":3: schedule: expected ITER:METRES"},
      {"robot_box = 1,2,3\n", ":1: robot_box expects six numbers"},
      {"metric =\n", ":1: metric has no value"},
      {"metric point-to-point\n", ":1: expected 'key = value', got 'metric point-to-point'"},
      {"= 3\n", ":1: expected 'key = value'"},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    SCOPED_TRACE(cases[i].text);
    const std::string path = config("bad" + std::to_string(i) + ".conf", cases[i].text);
    expectRefused("map", map({"--out", dir_ / "out", "--config", path}), path + ":", path + cases[i].names);
  }
  // A key of the other tool is unknown here.
  const std::string map_only = config("map_only.conf", "whole_metascan = true\n");
  expectRefused("register", registerPair({"--config", map_only}), map_only + ":1:", "unknown key 'whole_metascan'");
  const std::string register_only = config("register_only.conf", "all_points = true\n");
  expectRefused("map", map({"--out", dir_ / "out", "--config", register_only}), register_only + ":1:",
                "unknown key 'all_points'");
  // A file that is not there, or not a file.
  const std::string missing = dir_ / "missing.conf";
  expectRefused("map", map({"--out", dir_ / "out", "--config", missing}), "--config " + missing, "no such file");
  expectRefused("register", registerPair({"--config", missing}), "--config " + missing, "no such file");
  expectRefused("register", registerPair({"--config", dir_ / "seq"}), "--config", "not a regular file");
  expectRefused("register", registerPair({"--config"}), "--config", "needs a value");
}

TEST_F(SettingsFile, FlagsBeatTheFileWhichBeatsThePaperPreset)
{
  const std::string file = config("precedence.conf", "reduce = 0.2\n"            // a flag overrides it
                                                     "metascan_voxel = 0.1\n"    // overrides the paper's 0
                                                     "max_iterations = 20\n"     // the default is 50
                                                     "semantic = false\n");      // no flag to undo it
  const ToolRun r = map({"--out", dir_ / "out", "--paper", "--metascan", "--reduce", "0.1", "--config", file});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const std::string report = slurp(dir_ / "out/report.json");
  const std::string settings = settingsOf(report);
  const std::string from = settings.substr(settings.find("\"from\""));
  EXPECT_EQ(jsonValue(settings, "reduce"), "0.1") << settings;        // flag > file
  EXPECT_EQ(jsonValue(from, "reduce"), "\"flag\"") << from;
  EXPECT_EQ(jsonValue(settings, "metascan_voxel"), "0.1") << settings; // file > paper
  EXPECT_EQ(jsonValue(from, "metascan_voxel"), "\"config\"") << from;
  EXPECT_EQ(jsonValue(settings, "max_iterations"), "20") << settings;  // file > default
  EXPECT_EQ(jsonValue(settings, "semantic"), "false") << settings;
  EXPECT_EQ(jsonValue(settings, "metric"), "\"point-to-point\"") << settings; // paper > default
  EXPECT_EQ(jsonValue(from, "metric"), "\"paper\"") << from;
  EXPECT_EQ(jsonValue(settings, "whole_metascan"), "true") << settings;
  EXPECT_EQ(jsonValue(from, "whole_metascan"), "\"paper\"") << from;
  EXPECT_EQ(jsonValue(settings, "metascan_anchor"), "false") << settings; // the paper's metascan alone
  EXPECT_EQ(jsonValue(from, "metascan_anchor"), "\"paper\"") << from;
  EXPECT_EQ(jsonValue(settings, "back_face_culling"), "false") << settings;
  EXPECT_EQ(jsonValue(settings, "search"), "\"approximate\"") << settings;
  EXPECT_EQ(jsonValue(settings, "floor_height"), "1.25") << settings;
  EXPECT_EQ(jsonValue(from, "floor_height"), "\"default\"") << from;
  // What the mapper ran with says the same.
  EXPECT_NE(report.find("\"voxel_size_m\": 0.1"), std::string::npos) << report;
  EXPECT_EQ(jsonValue(report, "metric", report.find("\"total_ms\"")), "\"point-to-point\"") << report;
  EXPECT_NE(report.find("\"cull_back_faces\": false"), std::string::npos) << report;

  // The metric's own defaults yield to what is given: point to point without culling, unless
  // the file asks for it.
  const std::string cull = config("cull.conf", "back_face_culling = true\nmetric = point-to-plane\n");
  ASSERT_EQ(map({"--out", dir_ / "out2", "--metric", "point-to-point", "--config", cull}).exit_code, 0);
  const std::string culled = slurp(dir_ / "out2/report.json");
  EXPECT_EQ(jsonValue(settingsOf(culled), "metric"), "\"point-to-point\"") << culled; // the flag
  EXPECT_EQ(jsonValue(settingsOf(culled), "schedule"), "\"0:0.15,15:0.05\"") << culled;
  EXPECT_NE(culled.find("\"cull_back_faces\": true"), std::string::npos) << culled;

  // register: the flag's metric over the file's; the file's cap over the default.
  const std::string reg = config("register.conf", "metric = point-to-point\nmax_iterations = 2\nall_points = true\n");
  const ToolRun g = registerPair({"--metric", "point-to-plane", "--config", reg, "--out", dir_ / "a.pcd"});
  EXPECT_TRUE(g.exit_code == 0 || g.exit_code == 3) << describe(g);
  EXPECT_NE(g.out.find("metric: point-to-plane"), std::string::npos) << g.out;
  EXPECT_NE(g.out.find("  metric = point-to-plane  # flag"), std::string::npos) << g.out;
  EXPECT_NE(g.out.find("  max_iterations = 2  # config"), std::string::npos) << g.out;
  EXPECT_NE(g.out.find("  all_points = true  # config"), std::string::npos) << g.out;
  EXPECT_NE(g.out.find("config file: " + reg), std::string::npos) << g.out;
  EXPECT_NE(g.out.find("iterations 2 (0 on the source subset)"), std::string::npos) << g.out;
}

TEST_F(SettingsFile, ThePaperPresetRefusesAnotherSearchOrMetricWhereverGiven)
{
  for (const std::string& line : {"search = exact", "metric = point-to-plane"}) {
    SCOPED_TRACE(line);
    const std::string file = config("conflict.conf", line + "\n");
    expectRefused("map", map({"--out", dir_ / "out", "--paper", "--config", file}), file + ":1: " + line,
                  "the paper preset (--paper)");
    const std::string preset = config("preset.conf", "paper = true\n" + line + "\n");
    expectRefused("register", registerPair({"--config", preset}), preset + ":2: " + line,
                  "the paper preset (" + preset + ":1: paper = true)");
  }
  const std::string file = config("plane.conf", "paper = true\n");
  expectRefused("map", map({"--out", dir_ / "out", "--metric", "point-to-plane", "--config", file}),
                "--metric point-to-plane", "is point to point");
  // The paper's own values are no conflict.
  const std::string same = config("same.conf", "search = approximate\nmetric = point-to-point\n");
  const ToolRun r = registerPair({"--paper", "--config", same, "--out", dir_ / "a.pcd"});
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 3) << describe(r);
}

TEST_F(SettingsFile, RemovedFlagsNameTheKeyThatReplacesThem)
{
  const std::vector<std::pair<std::string, std::string>> shared = {
      {"--exact", "search = exact"},
      {"--max-iterations", "max_iterations = N"},
      {"--schedule", "schedule = ITER:METRES,..."},
      {"--profile-axis", "profile_axis = columns|rows"},
      {"--no-artefacts", "artefacts = false"}};
  auto map_only = std::vector<std::pair<std::string, std::string>>{
      {"--metascan-voxel", "metascan_voxel = M"},
      {"--whole-metascan", "whole_metascan = true"},
      {"--raw-metascan", "raw_metascan = true"},
      {"--no-back-face-culling", "back_face_culling = false"},
      {"--median", "median = true"},
      {"--floor-height", "floor_height = M"},
      {"--band", "band = M"},
      {"--no-learn-self-hits", "learn_self_hits = false"}};
  map_only.insert(map_only.end(), shared.begin(), shared.end());
  for (const auto& [flag, key] : map_only) {
    SCOPED_TRACE(flag);
    expectRefused("map", map({"--out", dir_ / "out", flag, "1"}), flag + " is now the settings file key `" + key + "`",
                  "--config FILE; see README");
  }
  auto register_flags = shared;
  register_flags.push_back({"--all-points", "all_points = true"});
  for (const auto& [flag, key] : register_flags) {
    SCOPED_TRACE(flag);
    expectRefused("register", registerPair({flag}), flag + " is now the settings file key `" + key + "`",
                  "--config FILE; see README");
  }
}

TEST_F(SettingsFile, FlagsRemovedIn050SayWhy)
{
  for (const std::string& flag : {"--cached", "--uncached", "--refine"}) {
    SCOPED_TRACE(flag);
    expectRefused("map", map({"--out", dir_ / "out", flag}), flag + ": removed in 0.5.0", "CHANGELOG.md");
    expectRefused("register", registerPair({flag}), flag + ": removed in 0.5.0", "CHANGELOG.md");
  }
}

TEST_F(SettingsFile, TheExamplePaperConfGivesWhatThePaperFlagGives)
{
  const std::string paper_conf = (kSourceDir / "examples/paper.conf").string();
  ASSERT_TRUE(fs::exists(paper_conf)) << paper_conf;
  ASSERT_EQ(map({"--out", dir_ / "flag", "--paper"}).exit_code, 0);
  const ToolRun file = map({"--out", dir_ / "file", "--config", paper_conf});
  ASSERT_EQ(file.exit_code, 0) << describe(file);
  const std::string poses = slurp(dir_ / "flag/poses.txt");
  ASSERT_FALSE(poses.empty());
  EXPECT_EQ(slurp(dir_ / "file/poses.txt"), poses);
  // The same values in effect (the sources differ: the preset's, the file's).
  const auto values = [](const std::string& report) {
    const std::string settings = settingsOf(report);
    const std::size_t at = settings.find("\"values\"");
    return settings.substr(at, settings.find('}', at) - at);
  };
  const std::string flag_report = slurp(dir_ / "flag/report.json"), file_report = slurp(dir_ / "file/report.json");
  EXPECT_EQ(values(file_report), values(flag_report));
  EXPECT_NE(values(flag_report).find("\"paper\": true"), std::string::npos) << flag_report;
  EXPECT_EQ(jsonValue(file_report, "iterations", file_report.find("\"total_ms\"")),
            jsonValue(flag_report, "iterations", flag_report.find("\"total_ms\"")));

  // register: the same transform and statistics.
  const ToolRun a = registerPair({"--paper", "--out", dir_ / "a.pcd"});
  const ToolRun b = registerPair({"--config", paper_conf, "--out", dir_ / "b.pcd"});
  const auto transform = [](const std::string& out) { // the 4x4 and the iteration count, not the times
    const std::size_t at = out.find("transform (source -> target):"), it = out.find("iterations ", at);
    return out.substr(at, out.find("converged:", at) - at) + out.substr(it, out.find(',', it) - it);
  };
  ASSERT_NE(a.out.find("transform"), std::string::npos) << describe(a);
  EXPECT_EQ(transform(b.out), transform(a.out)) << a.out << "\n" << b.out;
  EXPECT_EQ(b.exit_code, a.exit_code);
}
} // namespace
