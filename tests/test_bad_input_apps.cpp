// End-to-end tests of every pcl_semantic_* tool given what a new user gets wrong: a missing
// file, a directory instead of a file, a corrupt or truncated .pcd, an empty cloud, an all-NaN
// cloud, an unorganized cloud where an organized one is needed, wrong or missing flags, and an
// output path that cannot be written (under a regular file). Each must exit non-zero (1 = error,
// 2 = bad usage), say so in one line that names the input (or the flag), and leave no output.
// Output directories are written as a whole: a failed run leaves an older set untouched, a
// successful one replaces it completely.
#include <pcl_semantic/io/sequence_io.h>

#include <pcl/io/pcd_io.h>

#include "test_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <algorithm>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>
#include <sys/wait.h>

namespace fs = std::filesystem;

namespace
{
const std::string kBinDir = PCL_SEMANTIC_BIN_DIR;
/// A tool that hangs on bad input is as wrong as one that crashes; no case needs this long.
const int kTimeoutSeconds = 30;

using test_support::shellQuote;
using test_support::slurp;

struct TempDir : test_support::TempDir
{
  TempDir() : test_support::TempDir("bad_input_apps") {}
};

using RunResult = test_support::ToolRun;

/// Runs bin/pcl_semantic_<tool> with args (from `cwd`, so a default output lands there),
/// after the shell commands of `prefix` (e.g. a file size limit).
RunResult
runTool(const std::string& tool, const std::vector<std::string>& args, const std::string& cwd,
        const std::string& prefix = "")
{
  return test_support::runTool(tool, args, cwd, prefix, kTimeoutSeconds);
}

std::vector<std::string>
nonEmptyLines(const std::string& text)
{
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (line.find_first_not_of(" \t\r") != std::string::npos)
      lines.push_back(line);
  return lines;
}

std::string
describe(const RunResult& r)
{
  std::string what = "command: " + r.command + "\nexit code " + std::to_string(r.exit_code);
  if (r.exit_code == 124)
    what += " (hung: killed after " + std::to_string(kTimeoutSeconds) + " s)";
  else if (r.exit_code > 128)
    what += " (crashed: signal " + std::to_string(r.exit_code - 128) + ")";
  return what + "\nstderr:\n" + r.err;
}

/// Exit 1 and exactly one stderr line "pcl_semantic_<tool>: error: ..." containing `names`.
void
expectError(const std::string& tool, const RunResult& r, const std::string& names)
{
  EXPECT_EQ(r.exit_code, 1) << describe(r);
  const auto lines = nonEmptyLines(r.err);
  ASSERT_EQ(lines.size(), 1u) << "expected a one-line message\n" << describe(r);
  EXPECT_EQ(lines[0].rfind("pcl_semantic_" + tool + ": error: ", 0), 0u) << describe(r);
  EXPECT_NE(lines[0].find(names), std::string::npos) << "the message should name '" << names << "'\n"
                                                     << describe(r);
}

/// Exit 2; the first stderr line comes from the tool and names the flag; the usage follows.
void
expectUsageError(const std::string& tool, const RunResult& r, const std::string& names)
{
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  const auto lines = nonEmptyLines(r.err);
  ASSERT_FALSE(lines.empty()) << describe(r);
  EXPECT_EQ(lines[0].rfind("pcl_semantic_" + tool + ":", 0), 0u) << describe(r);
  EXPECT_NE(lines[0].find(names), std::string::npos) << "the message should name '" << names << "'\n"
                                                     << describe(r);
  EXPECT_NE(r.err.find("usage: pcl_semantic_" + tool), std::string::npos) << describe(r);
}

/// Nothing at `path`, and (if given) nothing at all in the directory meant for outputs.
void
expectNoOutput(const std::string& path, const std::string& output_dir = "")
{
  std::error_code ec;
  EXPECT_FALSE(fs::exists(path, ec)) << path << " was left behind";
  if (!output_dir.empty() && fs::is_directory(output_dir, ec))
    for (const auto& entry : fs::directory_iterator(output_dir))
      ADD_FAILURE() << "left behind in " << output_dir << ": " << entry.path().filename();
}

// ---- input files ---------------------------------------------------------------------------

/// An organized W x H scan of a sphere (radius 3 m, elevations -40..+40 deg), profile layout.
pcl::PointCloud<pcl::PointXYZ>
sphereScan()
{
  const int width = 40, height = 20;
  pcl::PointCloud<pcl::PointXYZ> cloud(width, height);
  for (int j = 0; j < height; ++j)
    for (int i = 0; i < width; ++i) {
      const double azimuth = 2 * M_PI * i / width, elevation = (-40.0 + 80.0 * j / (height - 1)) * M_PI / 180.0;
      auto& p = cloud.at(i, j);
      p.x = static_cast<float>(3.0 * std::cos(elevation) * std::cos(azimuth));
      p.y = static_cast<float>(3.0 * std::cos(elevation) * std::sin(azimuth));
      p.z = static_cast<float>(3.0 * std::sin(elevation));
    }
  return cloud;
}

enum class BadInput
{
  Missing,
  Directory,
  Corrupt,
  Truncated,
  Empty,
  AllNan,
  Unorganized
};

const char*
name(BadInput kind)
{
  switch (kind) {
  case BadInput::Missing: return "missing";
  case BadInput::Directory: return "directory";
  case BadInput::Corrupt: return "corrupt";
  case BadInput::Truncated: return "truncated";
  case BadInput::Empty: return "empty";
  case BadInput::AllNan: return "all_nan";
  case BadInput::Unorganized: return "unorganized";
  }
  return "?";
}

void
writeText(const std::string& path, const std::string& text)
{
  std::ofstream(path, std::ios::binary) << text;
}

/// Creates the bad input `kind` at `path` (a .pcd path).
void
makeBadPcd(BadInput kind, const std::string& path)
{
  switch (kind) {
  case BadInput::Missing:
    break;
  case BadInput::Directory:
    fs::create_directories(path);
    break;
  case BadInput::Corrupt:  // no PCD header at all, as when a user passes some other file
    writeText(path, "this is not a point cloud\n1 2 3\n");
    break;
  case BadInput::Truncated: {  // a copy interrupted half way
    ASSERT_EQ(pcl::io::savePCDFileBinary(path, sphereScan()), 0);
    fs::resize_file(path, fs::file_size(path) / 2);
    break;
  }
  case BadInput::Empty:  // PCL refuses to write an empty cloud, other writers do not
    writeText(path, "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\n"
                    "TYPE F F F\nCOUNT 1 1 1\nWIDTH 0\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 0\nDATA ascii\n");
    break;
  case BadInput::AllNan: {  // organized, every beam without a return
    auto cloud = sphereScan();
    for (auto& p : cloud.points)
      p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN();
    cloud.is_dense = false;
    ASSERT_EQ(pcl::io::savePCDFileBinary(path, cloud), 0);
    break;
  }
  case BadInput::Unorganized: {  // the right points, but height 1
    auto cloud = sphereScan();
    cloud.width = static_cast<std::uint32_t>(cloud.size());
    cloud.height = 1;
    ASSERT_EQ(pcl::io::savePCDFileBinary(path, cloud), 0);
    break;
  }
  }
}

// Unorganized is no bad input any more: the classifier labels such clouds (issue 12); the
// converter's profile reader still needs profile order (ConvertRejectsProfileScansThatAre...).
const std::vector<BadInput> kAllBadInputs = {BadInput::Missing,   BadInput::Directory, BadInput::Corrupt,
                                             BadInput::Truncated, BadInput::Empty,     BadInput::AllNan};

/// A two-scan sequence directory of sphere scans with identity odometry.
void
makeSequence(const std::string& dir)
{
  fs::create_directories(dir);
  pcl_semantic::saveScan((fs::path(dir) / "scan000.pcd").string(), sphereScan());
  pcl_semantic::saveScan((fs::path(dir) / "scan001.pcd").string(), sphereScan());
  writeText((fs::path(dir) / "odometry.txt").string(), "0 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n");
}

// ---- the tools ---------------------------------------------------------------------------

class BadInputApps : public ::testing::Test
{
protected:
  void
  SetUp() override
  {
    for (const char* tool : {"simulate", "convert", "classify", "register", "map"})
      if (!fs::exists(kBinDir + "/pcl_semantic_" + tool))
        GTEST_SKIP() << kBinDir << "/pcl_semantic_" << tool << " not built";
    good_ = dir_ / "good.pcd";
    ASSERT_EQ(pcl::io::savePCDFileBinary(good_, sphereScan()), 0);
    regular_file_ = dir_ / "regular_file";
    writeText(regular_file_, "a plain file, not a directory\n");
  }

  TempDir dir_;
  std::string good_, regular_file_;
};

TEST_F(BadInputApps, ClassifyRejectsEveryBadInputScan)
{
  for (BadInput kind : kAllBadInputs) {
    SCOPED_TRACE(name(kind));
    const std::string in = dir_ / (std::string(name(kind)) + ".pcd"), out = dir_ / "labelled.pcd";
    makeBadPcd(kind, in);
    expectError("classify", runTool("classify", {in, out}, dir_.path.string()), in);
    expectNoOutput(out);
  }
}

TEST_F(BadInputApps, ClassifyRejectsUnwritableOutputAndBadFlags)
{
  const std::string out = regular_file_ + "/labelled.pcd";
  expectError("classify", runTool("classify", {good_, out}, dir_.path.string()), out);
  expectNoOutput(out);

  const std::string ok_out = dir_ / "labelled.pcd";
  const std::string cwd = dir_.path.string();
  expectUsageError("classify", runTool("classify", {good_}, cwd), "missing argument");
  expectUsageError("classify", runTool("classify", {good_, ok_out, "--bogus"}, cwd), "--bogus");
  expectUsageError("classify", runTool("classify", {good_, ok_out, "--tau"}, cwd), "--tau");
  expectUsageError("classify", runTool("classify", {good_, ok_out, "--tau", "twenty"}, cwd), "--tau");
  expectUsageError("classify", runTool("classify", {good_, ok_out, "--tau", "95"}, cwd), "--tau");
  expectUsageError("classify", runTool("classify", {good_, ok_out, "--mode", "fast"}, cwd), "--mode");
  expectUsageError("classify", runTool("classify", {good_, ok_out, "--profile-axis", "x"}, cwd), "--profile-axis");
  expectNoOutput(ok_out);
}

TEST_F(BadInputApps, RegisterRejectsEveryBadInputScanAsSourceOrTarget)
{
  for (BadInput kind : kAllBadInputs)
    for (bool as_source : {true, false}) {
      SCOPED_TRACE(std::string(name(kind)) + (as_source ? " source" : " target"));
      const std::string bad = dir_ / (std::string(name(kind)) + ".pcd"), out_dir = dir_ / "out";
      fs::remove_all(bad);
      fs::create_directories(out_dir);
      makeBadPcd(kind, bad);
      const std::string out = out_dir + "/aligned.pcd";
      const auto r = runTool("register", {as_source ? bad : good_, as_source ? good_ : bad, "--out", out},
                             dir_.path.string());
      expectError("register", r, bad);
      expectNoOutput(out, out_dir);
      fs::remove_all(out_dir);
    }
}

TEST_F(BadInputApps, RegisterRejectsBadGuessUnwritableOutputAndBadFlags)
{
  const std::string cwd = dir_.path.string(), out_dir = dir_ / "out", out = out_dir + "/aligned.pcd";
  fs::create_directories(out_dir);
  const std::string missing_guess = dir_ / "missing_guess.txt";
  expectError("register", runTool("register", {good_, good_, "--guess", missing_guess, "--out", out}, cwd),
              missing_guess);
  const std::string corrupt_guess = dir_ / "corrupt_guess.txt";
  writeText(corrupt_guess, "1 0 0 0\n0 1 0 zero\n");
  expectError("register", runTool("register", {good_, good_, "--guess", corrupt_guess, "--out", out}, cwd),
              corrupt_guess);
  const std::string short_guess = dir_ / "short_guess.txt";
  writeText(short_guess, "1 0 0\n");
  expectError("register", runTool("register", {good_, good_, "--guess", short_guess, "--out", out}, cwd),
              short_guess);
  expectNoOutput(out, out_dir);

  const std::string unwritable = regular_file_ + "/aligned.pcd";
  expectError("register", runTool("register", {good_, good_, "--out", unwritable}, cwd), unwritable);
  expectNoOutput(unwritable);

  expectUsageError("register", runTool("register", {good_, "--out", out}, cwd), "missing argument");
  expectUsageError("register", runTool("register", {good_, good_, "--out"}, cwd), "--out");
  expectUsageError("register", runTool("register", {good_, good_, "--bogus", "--out", out}, cwd), "--bogus");
  // Flags moved into the settings file name the key; bad values there name the file and line.
  expectUsageError("register", runTool("register", {good_, good_, "--exact", "--out", out}, cwd),
                   "--exact is now the settings file key `search = exact`");
  expectUsageError("register", runTool("register", {good_, good_, "--max-iterations", "0", "--out", out}, cwd),
                   "--max-iterations is now the settings file key `max_iterations = N`");
  const std::string bad_config = dir_ / "bad.conf";
  writeText(bad_config, "search = exact\nmax_iterations = 0\n");
  expectUsageError("register", runTool("register", {good_, good_, "--config", bad_config, "--out", out}, cwd),
                   bad_config + ":2: max_iterations must lie in");
  expectUsageError("register", runTool("register", {good_, good_, "--metric", "point-to-line", "--out", out}, cwd),
                   "--metric must be point-to-plane or point-to-point, got 'point-to-line'");
  expectNoOutput(out, out_dir);
  // No output named: the default aligned.pcd must not appear in the working directory either.
  expectNoOutput(dir_ / "aligned.pcd");
}

TEST_F(BadInputApps, MapRejectsEveryBadInputScanInTheSequence)
{
  // (A missing scan000.pcd, or a directory of that name, just makes a shorter sequence.)
  for (BadInput kind : {BadInput::Corrupt, BadInput::Truncated, BadInput::Empty, BadInput::AllNan}) {
    SCOPED_TRACE(name(kind));
    const std::string seq = dir_ / (std::string("seq_") + name(kind)), out = dir_ / "map_out";
    makeSequence(seq);
    const std::string scan = seq + "/scan000.pcd";
    fs::remove(scan);
    makeBadPcd(kind, scan);
    expectError("map", runTool("map", {seq, "--out", out}, dir_.path.string()), "scan000.pcd");
    expectNoOutput(out + "/map.pcd", out);
    fs::remove_all(out);
  }
}

TEST_F(BadInputApps, MapRejectsBadSequenceDirectoriesAndPoseFiles)
{
  const std::string cwd = dir_.path.string(), out = dir_ / "map_out";
  const std::string missing = dir_ / "no_such_sequence";
  expectError("map", runTool("map", {missing, "--out", out}, cwd), missing);
  expectError("map", runTool("map", {regular_file_, "--out", out}, cwd), regular_file_);
  const std::string empty = dir_ / "empty_sequence";
  fs::create_directories(empty);
  expectError("map", runTool("map", {empty, "--out", out}, cwd), empty);

  const std::string seq = dir_ / "seq";
  makeSequence(seq);
  const std::string odometry = seq + "/odometry.txt";
  // A missing odometry.txt is allowed (the mapper predicts); a broken one is an error.
  writeText(odometry, "0 0 0 0 0 0 0 1\n1 0 0 zero 0 0 0 1\n");
  expectError("map", runTool("map", {seq, "--out", out}, cwd), odometry);
  writeText(odometry, "0 0 0 0 0 0 0 1\n");  // no pose for scan001
  expectError("map", runTool("map", {seq, "--out", out}, cwd), odometry);
  fs::remove(odometry);
  fs::create_directories(odometry);
  expectError("map", runTool("map", {seq, "--out", out}, cwd), odometry);
  expectNoOutput(out + "/map.pcd", out);
}

TEST_F(BadInputApps, MapRejectsUnwritableOutputAndBadFlags)
{
  const std::string cwd = dir_.path.string(), seq = dir_ / "seq";
  makeSequence(seq);
  const std::string under_file = regular_file_ + "/map_out";
  expectError("map", runTool("map", {seq, "--out", under_file}, cwd), under_file);
  expectNoOutput(under_file);
  expectError("map", runTool("map", {seq, "--out", regular_file_}, cwd), regular_file_);

  const std::string out = dir_ / "map_out";
  expectUsageError("map", runTool("map", {seq}, cwd), "--out");
  expectUsageError("map", runTool("map", {seq, "--out"}, cwd), "--out");
  expectUsageError("map", runTool("map", {"--out", out}, cwd), "missing argument");
  expectUsageError("map", runTool("map", {seq, "--out", out, "--bogus"}, cwd), "--bogus");
  expectUsageError("map", runTool("map", {seq, "--out", out, "--reduce", "-1"}, cwd), "--reduce");
  expectUsageError("map", runTool("map", {seq, "--out", out, "--exact"}, cwd),
                   "--exact is now the settings file key `search = exact`");
  expectUsageError("map", runTool("map", {seq, "--out", out, "--profile-axis", "rows"}, cwd),
                   "--profile-axis is now the settings file key `profile_axis = columns|rows`");
  const std::string bad_config = dir_ / "bad.conf";
  writeText(bad_config, "search = exact\nprofile_axis = diagonal\n");
  expectUsageError("map", runTool("map", {seq, "--out", out, "--config", bad_config}, cwd),
                   bad_config + ":2: profile_axis must be columns or rows, got 'diagonal'");
  expectUsageError("map", runTool("map", {seq, "--out", out, "--config", dir_ / "no.conf"}, cwd),
                   "--config " + dir_ / "no.conf" + ": no such file");
  expectNoOutput(out);
}

TEST_F(BadInputApps, SimulateRejectsUnwritableOutputAndBadFlags)
{
  const std::string cwd = dir_.path.string();
  const std::string under_file = regular_file_ + "/sequence";
  expectError("simulate", runTool("simulate", {under_file, "--scans", "1", "--profiles", "20", "--points", "10"}, cwd),
              under_file);
  expectNoOutput(under_file);
  expectError("simulate", runTool("simulate", {regular_file_, "--scans", "1", "--profiles", "20", "--points", "10"}, cwd),
              regular_file_);

  const std::string out = dir_ / "sequence";
  expectUsageError("simulate", runTool("simulate", {}, cwd), "missing argument");
  expectUsageError("simulate", runTool("simulate", {out, "--scans"}, cwd), "--scans");
  expectUsageError("simulate", runTool("simulate", {out, "--scans", "0"}, cwd), "--scans");
  expectUsageError("simulate", runTool("simulate", {out, "--scans", "many"}, cwd), "--scans");
  expectUsageError("simulate", runTool("simulate", {out, "--scene", "moon"}, cwd), "--scene");
  expectUsageError("simulate", runTool("simulate", {out, "--seed", "1.5"}, cwd), "--seed");
  expectUsageError("simulate", runTool("simulate", {out, "--sigma", "-0.1"}, cwd), "--sigma");
  expectUsageError("simulate", runTool("simulate", {out, "--bogus"}, cwd), "--bogus");
  expectUsageError("simulate", runTool("simulate", {out, "extra_argument"}, cwd), "extra_argument");
  expectNoOutput(out);
}

// ---- output sets: complete or untouched ----------------------------------------------------

const std::vector<std::string> kMapOutputs = {"floor_band.png", "floorplan.png", "map.pcd", "map_side.png", "map_top.png",
                                              "poses.txt", "report.json"};

/// A stand-in for an older run's output set: each file holds "old <name>".
void
writeOldSet(const std::string& dir, const std::vector<std::string>& names)
{
  fs::create_directories(dir);
  for (const auto& name : names)
    writeText((fs::path(dir) / name).string(), "old " + name);
}

/// Every entry of `dir` with its content.
std::map<std::string, std::string>
contentsOf(const std::string& dir)
{
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::directory_iterator(dir))
    files[entry.path().filename().string()] = slurp(entry.path().string());
  return files;
}

std::vector<std::string>
namesIn(const std::string& dir)
{
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir))
    names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

/// Hidden entries beside `dir` whose names start with "." + its name (a run's temporaries).
std::vector<std::string>
temporariesBeside(const std::string& dir)
{
  std::vector<std::string> found;
  const std::string stem = "." + fs::path(dir).filename().string();
  for (const auto& entry : fs::directory_iterator(fs::path(dir).parent_path()))
    if (entry.path().filename().string().rfind(stem, 0) == 0)
      found.push_back(entry.path().filename().string());
  return found;
}

/// Shell commands that make every file the tool writes fail beyond `bytes` (as a full disk
/// would), with an error rather than SIGXFSZ.
std::string
fileSizeLimit(std::size_t bytes)
{
  return "trap '' XFSZ && prlimit --fsize=" + std::to_string(bytes) + " -- ";
}

/// A small simulated sequence (corridor, 60 x 45 points per scan): unlike the sphere scans it
/// has a floor, so pcl_semantic_map gets as far as writing every output.
void
makeSimulatedSequence(const std::string& dir, int scans)
{
  const RunResult r = runTool("simulate", {dir, "--scans", std::to_string(scans), "--profiles", "60", "--points", "45"},
                              fs::path(dir).parent_path().string());
  ASSERT_EQ(r.exit_code, 0) << describe(r);
}

/// Exit 1 after mapping began: warnings about earlier scans and notes (what was assumed) may
/// come first, the error line (naming `names`) is the last.
void
expectLateError(const std::string& tool, const RunResult& r, const std::string& names)
{
  EXPECT_EQ(r.exit_code, 1) << describe(r);
  const auto lines = nonEmptyLines(r.err);
  ASSERT_FALSE(lines.empty()) << describe(r);
  EXPECT_EQ(lines.back().rfind("pcl_semantic_" + tool + ": error: ", 0), 0u) << describe(r);
  EXPECT_NE(lines.back().find(names), std::string::npos) << "the message should name '" << names << "'\n"
                                                         << describe(r);
  for (std::size_t i = 0; i + 1 < lines.size(); ++i)
    EXPECT_TRUE(lines[i].find(": warning: ") != std::string::npos || lines[i].find(": note: ") != std::string::npos)
        << describe(r);
}

bool
havePrlimit()
{
  return std::system("prlimit --version >/dev/null 2>&1") == 0;
}

TEST_F(BadInputApps, MapFailureLeavesTheOlderOutputSetUntouched)
{
  const std::string cwd = dir_.path.string(), out = dir_ / "map_out";
  writeOldSet(out, kMapOutputs);
  const auto old = contentsOf(out);

  // An unreadable scan found late, after two scans were registered.
  const std::string late = dir_ / "seq_late";
  makeSimulatedSequence(late, 3);
  fs::remove(late + "/scan002.pcd");
  makeBadPcd(BadInput::Truncated, late + "/scan002.pcd");
  expectLateError("map", runTool("map", {late, "--out", out, "--quiet"}, cwd), "scan002.pcd");
  EXPECT_EQ(contentsOf(out), old);
  EXPECT_EQ(temporariesBeside(out), std::vector<std::string>{});

  // Writing fails half way through the outputs (poses.txt fits, map.pcd does not).
  if (!havePrlimit())
    GTEST_SKIP() << "prlimit not found";
  const std::string seq = dir_ / "seq";
  makeSimulatedSequence(seq, 2);
  expectLateError("map", runTool("map", {seq, "--out", out, "--quiet"}, cwd, fileSizeLimit(4096)),
                  out + "/map.pcd: could not be written");
  EXPECT_EQ(contentsOf(out), old) << "an older set is kept whole, never mixed with new files";
  EXPECT_EQ(temporariesBeside(out), std::vector<std::string>{});
}

TEST_F(BadInputApps, MapReplacesAnOlderOutputSetCompletely)
{
  const std::string cwd = dir_.path.string(), seq = dir_ / "seq", out = dir_ / "map_out";
  makeSimulatedSequence(seq, 2);
  writeOldSet(out, kMapOutputs);
  writeText(out + "/.map.pcd.tmp4711", "what a killed run left"); // writeFileAtomically's temporary
  const RunResult r = runTool("map", {seq, "--out", out, "--quiet"}, cwd);
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(namesIn(out), kMapOutputs) << "exactly the new set, nothing stale";
  for (const auto& [name, text] : contentsOf(out))
    EXPECT_NE(text, "old " + name) << name << " was not replaced";
  EXPECT_GT(pcl_semantic::loadLabelledScan(out + "/map.pcd")->size(), 0u);
  EXPECT_EQ(temporariesBeside(out), std::vector<std::string>{});

  // A directory that holds anything else is the user's: refused before the work, untouched.
  writeText(out + "/my_notes.txt", "keep me");
  const auto before = contentsOf(out);
  expectError("map", runTool("map", {seq, "--out", out, "--quiet"}, cwd), "my_notes.txt");
  EXPECT_EQ(contentsOf(out), before);
  expectError("map", runTool("map", {seq, "--out", seq, "--quiet"}, cwd), seq + ": holds '");
}

TEST_F(BadInputApps, MapReportIsStrictJsonWhateverTheFileNames)
{
  if (std::system("python3 -c 'import json' >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "python3 not found";
  const std::string cwd = dir_.path.string(), out = dir_ / "map_out";
  // Quotes, a backslash, a tab, a newline and a byte that is not UTF-8 in the sequence's path.
  const std::string seq = dir_ / "seq \"quoted\" back\\slash\ttab\nline \xe9";
  makeSimulatedSequence(seq, 2);
  const RunResult r = runTool("map", {seq, "--out", out, "--quiet"}, cwd);
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const std::string check = dir_ / "check.py";
  writeText(check, "import json, sys\n"
                   "def refuse(c): raise ValueError('non-standard constant ' + c)\n"
                   "d = json.load(open(sys.argv[1], encoding='utf-8'), parse_constant=refuse)\n"
                   "open(sys.argv[2], 'wb').write(d['sequence'].encode('utf-8'))\n"
                   "assert len(d['scans']) == 2 and d['scans'][1]['file'].endswith('scan001.pcd'), d\n");
  const std::string command = "python3 " + shellQuote(check) + " " + shellQuote(out + "/report.json") + " " +
                              shellQuote(dir_ / "sequence.txt") + " 2>" + shellQuote(dir_ / "python.err");
  ASSERT_EQ(std::system(command.c_str()), 0) << slurp(dir_ / "python.err") << "\n" << slurp(out + "/report.json");
  std::string expected = seq;
  expected.replace(expected.size() - 1, 1, "\xef\xbf\xbd"); // the stray byte, as U+FFFD
  EXPECT_EQ(slurp(dir_ / "sequence.txt"), expected);
}

TEST_F(BadInputApps, SimulateReplacesAnOlderSequenceCompletely)
{
  const std::string cwd = dir_.path.string(), out = dir_ / "sequence";
  // An earlier, longer run: five scans. The new one has two; none of the old may survive.
  std::vector<std::string> old_set = {"odometry.txt", "groundtruth.txt"};
  for (int k = 0; k < 5; ++k)
    for (const auto& name : {pcl_semantic::scanFileName(k), pcl_semantic::labelFileName(k)})
      old_set.push_back(name);
  writeOldSet(out, old_set);
  const RunResult r = runTool("simulate", {out, "--scans", "2", "--profiles", "20", "--points", "10"}, cwd);
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(namesIn(out), (std::vector<std::string>{"groundtruth.txt", "odometry.txt", "scan000.pcd",
                                                    "scan000_labels.pcd", "scan001.pcd", "scan001_labels.pcd"}));
  EXPECT_EQ(pcl_semantic::readSequenceDirectory(out).scan_files.size(), 2u);
  EXPECT_EQ(temporariesBeside(out), std::vector<std::string>{});
  EXPECT_EQ(nonEmptyLines(r.err), std::vector<std::string>{}) << "no warning about stale scans needed";
}

TEST_F(BadInputApps, SimulateFailureLeavesTheOlderSequenceUntouched)
{
  const std::string cwd = dir_.path.string(), out = dir_ / "sequence";
  writeOldSet(out, {"scan000.pcd", "scan000_labels.pcd", "odometry.txt", "groundtruth.txt"});
  const auto old = contentsOf(out);
  const std::vector<std::string> args = {out, "--scans", "2", "--profiles", "20", "--points", "10"};
  writeText(out + "/README", "not a sequence file");
  expectError("simulate", runTool("simulate", args, cwd), "README");
  fs::remove(out + "/README");
  EXPECT_EQ(contentsOf(out), old);

  if (!havePrlimit())
    GTEST_SKIP() << "prlimit not found";
  // A 20 x 10 scan takes about 2.6 kB, its labels about 4.2 kB: the labels fail to be written.
  expectError("simulate", runTool("simulate", args, cwd, fileSizeLimit(3000)),
              out + "/scan000_labels.pcd: could not be written");
  EXPECT_EQ(contentsOf(out), old);
  EXPECT_EQ(temporariesBeside(out), std::vector<std::string>{});
}

TEST_F(BadInputApps, RegisterRejectsAGuessThatIsNotRigid)
{
  const std::string cwd = dir_.path.string(), out_dir = dir_ / "out", out = out_dir + "/aligned.pcd";
  fs::create_directories(out_dir);
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"scaled", "2 0 0 0\n0 2 0 0\n0 0 2 0\n0 0 0 1\n"},
      {"sheared", "1 0.5 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n"},
      {"mirrored", "1 0 0 0\n0 1 0 0\n0 0 -1 0\n0 0 0 1\n"},
      {"projective", "1 0 0 0\n0 1 0 0\n0 0 1 0\n0.1 0 0 1\n"},
      {"homogeneous_scale", "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 2\n"},
      {"zero", "0 0 0 0\n0 0 0 0\n0 0 0 0\n0 0 0 0\n"},
      {"nan", "1 0 0 nan\n0 1 0 0\n0 0 1 0\n0 0 0 1\n"},
      {"inf", "1 0 0 0\n0 1 0 inf\n0 0 1 0\n0 0 0 1\n"}};
  for (const auto& [name, text] : bad) {
    SCOPED_TRACE(name);
    const std::string guess = dir_ / ("guess_" + name + ".txt");
    writeText(guess, text);
    const RunResult r = runTool("register", {good_, good_, "--guess", guess, "--out", out}, cwd);
    expectError("register", r, guess);
    if (name != "nan" && name != "inf")
      EXPECT_NE(r.err.find("not a rigid transform"), std::string::npos) << describe(r);
    expectNoOutput(out, out_dir);
  }
  // A rotation printed with six decimals is rigid enough; so is a TUM line.
  const double c = std::cos(0.2), s = std::sin(0.2);
  char rotation[256];
  std::snprintf(rotation, sizeof(rotation), "%.6f %.6f 0 0.1\n%.6f %.6f 0 0\n0 0 1 0\n0 0 0 1\n", c, -s, s, c);
  for (const std::string text : {std::string(rotation), std::string("0 0.1 0 0 0 0 0.0998334 0.9950042\n")}) {
    const std::string guess = dir_ / "guess_rigid.txt";
    writeText(guess, text);
    const RunResult r = runTool("register", {good_, good_, "--guess", guess, "--out", out}, cwd);
    EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 3) << text << describe(r); // 3: did not converge
    fs::remove(out);
  }
}

TEST_F(BadInputApps, MapAndRegisterAcceptAnUnorganizedScan)
{
  // A simulated corridor pair whose first scan is stored with height 1 (same points):
  // labelled by the classifier's unorganized path, mapped and registered like the organized one.
  const std::string seq = dir_ / "seq_unorganized", out = dir_ / "map_out", aligned = dir_ / "aligned.pcd";
  const RunResult sim = runTool("simulate", {seq, "--scans", "2", "--profiles", "90", "--points", "60"}, dir_.path.string());
  ASSERT_EQ(sim.exit_code, 0) << describe(sim);
  auto scan = pcl_semantic::loadScan(seq + "/scan000.pcd");
  scan->width = static_cast<std::uint32_t>(scan->size());
  scan->height = 1;
  pcl_semantic::saveScan(seq + "/scan000.pcd", *scan);
  const RunResult map = runTool("map", {seq, "--out", out, "--quiet"}, dir_.path.string());
  EXPECT_EQ(map.exit_code, 0) << describe(map);
  EXPECT_TRUE(fs::exists(out + "/map.pcd")) << describe(map);
  const RunResult reg =
      runTool("register", {seq + "/scan000.pcd", seq + "/scan001.pcd", "--out", aligned}, dir_.path.string());
  EXPECT_TRUE(reg.exit_code == 0 || reg.exit_code == 3) << describe(reg); // 3: did not converge
  EXPECT_TRUE(fs::exists(aligned)) << describe(reg);
}

TEST_F(BadInputApps, ConvertRejectsEveryBadProfileScan)
{
  // Unorganized is the expected input of --format profiles, so it is not a bad input here.
  for (BadInput kind : {BadInput::Missing, BadInput::Directory, BadInput::Corrupt, BadInput::Truncated,
                        BadInput::Empty, BadInput::AllNan}) {
    SCOPED_TRACE(name(kind));
    const std::string in = dir_ / (std::string(name(kind)) + ".pcd"), out = dir_ / "sequence";
    makeBadPcd(kind, in);
    expectError("convert", runTool("convert", {"--format", "profiles", in, out}, dir_.path.string()), in);
    expectNoOutput(out);
  }
}

TEST_F(BadInputApps, ConvertRejectsProfileScansThatAreNotInProfileOrder)
{
  // A user's ordinary cloud (here: points stored row by row, the organized layout written as
  // height 1) is not in raw profile order; convert must say so, not run out of memory.
  const std::string in = dir_ / "row_order.pcd", out = dir_ / "sequence";
  makeBadPcd(BadInput::Unorganized, in);
  expectError("convert", runTool("convert", {"--format", "profiles", in, out}, dir_.path.string()), in);
  expectNoOutput(out);
  expectError("convert", runTool("convert", {"--format", "profiles", good_, out}, dir_.path.string()), good_);
  expectNoOutput(out);
}

TEST_F(BadInputApps, ConvertRejectsBad3dtkScansUnwritableOutputAndBadFlags)
{
  const std::string cwd = dir_.path.string(), out = dir_ / "sequence";
  const std::string scans = dir_ / "uos";
  fs::create_directories(scans);
  writeText(scans + "/scan000.3d", "100 0 250\n100 x 250\n");
  writeText(scans + "/scan000.pose", "0 0 0\n0 0 0\n");
  expectError("convert", runTool("convert", {"--format", "3dtk", scans, out}, cwd), scans + "/scan000.3d");
  expectNoOutput(out);
  writeText(scans + "/scan000.3d", "");
  expectError("convert", runTool("convert", {"--format", "3dtk", scans, out}, cwd), scans + "/scan000.3d");
  expectNoOutput(out);
  writeText(scans + "/scan000.3d", "100 0 250\n110 0 250\n");
  writeText(scans + "/scan000.pose", "0 0 0\n");
  expectError("convert", runTool("convert", {"--format", "3dtk", scans, out}, cwd), scans + "/scan000.pose");
  expectNoOutput(out);

  const std::string under_file = regular_file_ + "/sequence";
  expectError("convert", runTool("convert", {"--format", "profiles", good_, under_file}, cwd), under_file);
  expectNoOutput(under_file);

  expectUsageError("convert", runTool("convert", {good_, out}, cwd), "--format");
  expectUsageError("convert", runTool("convert", {"--format"}, cwd), "--format");
  expectUsageError("convert", runTool("convert", {"--format", "las", good_, out}, cwd), "las");
  expectUsageError("convert", runTool("convert", {"--format", "profiles", good_}, cwd), "IN and OUT");
  expectUsageError("convert", runTool("convert", {"--format", "profiles", good_, out, "--bogus"}, cwd), "--bogus");
  expectNoOutput(out);
}
} // namespace
