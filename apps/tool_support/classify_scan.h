#pragma once
/// \file classify_scan.h
/// The one "label an unlabelled scan with the default classifier" of the tools and benchmarks.

#include <tool_support/command_line.h>
#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/classification/self_hit_region.h>
#include <pcl_semantic/common/point_types.h>
#include <pcl_semantic/registration/paper_preset.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <string>
#include <vector>

namespace pcl_semantic
{
/// Labels `scan` with a default GradientClassifier (organized: the paper's profile gradient,
/// profiles along the columns or, with `profiles_along_rows`, the rows as in a 3DTK pitching
/// scan; unorganized: recovered scan grid or local surfaces); `paper_rule`: the paper's
/// gradient rule (setPaperPreset) instead of the default Central mode; `self_hits`: the
/// artefact region (default none: no robot assumed). Throws what the classifier throws.
inline pcl::PointCloud<PointXYZSemantic>::Ptr
classifyScan(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& scan, bool profiles_along_rows = false,
             bool paper_rule = false, const SelfHitRegion& self_hits = SelfHitRegion())
{
  using Classifier = GradientClassifier<pcl::PointXYZ, PointXYZSemantic>;
  Classifier classifier;
  if (profiles_along_rows)
    classifier.setProfileAxis(Classifier::ProfileAxis::Rows);
  if (paper_rule)
    setPaperPreset(classifier);
  classifier.setArtefactRegion(self_hits);
  classifier.setInputCloud(scan);
  pcl::PointCloud<PointXYZSemantic>::Ptr labelled(new pcl::PointCloud<PointXYZSemantic>);
  classifier.filter(*labelled);
  return labelled;
}

/// The tools' self-hit usage lines (--robot-box, --no-artefacts, --no-learn-self-hits).
constexpr const char* kSelfHitUsage =
    "  --robot-box XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX   the robot's box in the sensor frame (m): its\n"
    "                        points are labelled artefact (self-hits)\n"
    "  --no-learn-self-hits  do not learn the self-hit region from the scans (default: learned\n"
    "                        from 6 or more scans: what stays fixed in the sensor frame while\n"
    "                        the robot moves, floor and ceiling excepted; fewer: none)\n"
    "  --no-artefacts        no self-hit handling at all (neither box nor learned region)\n";

/// What a tool's self-hit handling is asked for: `artefacts` false = none at all; a robot box
/// "XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX" ("" or "none": no box); `learn`: from the scans given.
/// `where_off` names what switched it off, for the note.
struct SelfHitChoice
{
  bool artefacts = true;
  std::string robot_box;
  bool learn = true;
  std::string where_off = "--no-artefacts";
};

/// The self-hit region a tool uses: the box if given, plus what `learn_from` teaches
/// (SelfHitRegion::learn: 6 or more scans of one robot). `note` gets one line saying what was
/// used.
inline SelfHitRegion
selfHitRegion(const SelfHitChoice& choice, const std::vector<pcl::PointCloud<pcl::PointXYZ>::ConstPtr>& learn_from,
              std::string& note)
{
  SelfHitRegion region;
  if (!choice.artefacts) {
    note = "off (" + choice.where_off + ")";
    return region;
  }
  if (!choice.robot_box.empty() && choice.robot_box != "none") {
    const auto b = parseRobotBox("--robot-box", choice.robot_box);
    region.setBox(Eigen::Vector3f(float(b[0]), float(b[1]), float(b[2])),
                  Eigen::Vector3f(float(b[3]), float(b[4]), float(b[5])));
    note = "robot box " + choice.robot_box;
  }
  if (choice.learn && !learn_from.empty()) {
    const bool learned = region.learn(learn_from);
    note += std::string(note.empty() ? "" : "; ") + (learned ? "learned: " : "none: ") + region.getLearnMessage();
  }
  if (note.empty())
    note = "none (no robot assumed: --robot-box)";
  return region;
}

/// The same from the flags --robot-box, --no-learn-self-hits and --no-artefacts.
inline SelfHitRegion
selfHitRegion(const CommandLine& cl, const std::vector<pcl::PointCloud<pcl::PointXYZ>::ConstPtr>& learn_from,
              std::string& note)
{
  return selfHitRegion(SelfHitChoice{!cl.has("--no-artefacts"), cl.get("--robot-box", ""), !cl.has("--no-learn-self-hits")},
                       learn_from, note);
}
} // namespace pcl_semantic
