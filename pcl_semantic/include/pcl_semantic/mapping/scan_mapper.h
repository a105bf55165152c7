#pragma once
/// \file scan_mapper.h
/// 6D SLAM of a scan sequence (paper sections 3 and 4): classify, reduce, register each scan
/// against its predecessor (pairwise) or against all registered scans (metascan).

#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/filters/label_preserving_reduction.h>
#include <pcl_semantic/registration/registration_result.h>
#include <pcl_semantic/registration/semantic_icp.h>

#include <Eigen/Geometry>
#include <pcl/point_cloud.h>

#include <string>
#include <vector>

namespace pcl_semantic
{
/// Registers scans one at a time as they arrive (addScan), so it runs online on a robot, or
/// a whole sequence. Scan 0 keeps its initial pose and anchors the map frame; scan i starts
/// from the registered pose of scan i−1 composed with the odometry increment
/// odo_{i−1}⁻¹ · odo_i. Every match is checked; a doubtful one (not converged, too few pairs,
/// a large residual, or too little overlap: the paper's RoboCup 2004 problem) is reported in
/// the scan's warnings, naming the scan, instead of being silently accepted.
class ScanMapper
{
public:
  using Icp = SemanticIterativeClosestPoint<PointXYZSemantic>;
  using LabelledCloud = pcl::PointCloud<PointXYZSemantic>;

  struct Options
  {
    bool semantic = true;                       ///< forest of trees (false: one tree)
    Icp::SearchMode search_mode = Icp::SearchMode::Cached; ///< approximate answers, leaf cache
    bool exact_refinement = false;              ///< exact search after approximate convergence
    bool metascan = false;                      ///< register against all scans so far
    double voxel_size = 0.0;                    ///< label-preserving reduction; 0 = all points
    int max_iterations = 50;
    std::vector<Icp::DistanceStep> schedule{{0, 0.15}, {15, 0.05}};
    bool global_relaxation = false;             ///< pcl::registration::LUM after the sequence
    int relaxation_iterations = 5;
    double relaxation_pair_distance = 0.05;     ///< LUM pairs this close or closer (m)
    // Doubtful-match thresholds.
    std::size_t min_pairs = 200;
    double max_rms = 0.04;                      ///< m
    double min_overlap = 0.25;                  ///< pairs / source points taking part
  };

  struct ScanRecord
  {
    int index = 0;
    std::string name;
    Eigen::Isometry3d initial_pose = Eigen::Isometry3d::Identity(); ///< from odometry
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();         ///< registered
    std::size_t points = 0;          ///< valid points of the scan
    std::size_t reduced_points = 0;  ///< points used for matching
    std::array<std::size_t, kNumLabels> label_counts{};
    double classify_ms = 0.0, reduce_ms = 0.0;
    RegistrationResult registration; ///< empty for scan 0
    std::vector<std::string> warnings;
  };

  ScanMapper();

  void setOptions(const Options& options);
  const Options& getOptions() const { return options_; }
  /// The classifier used on every scan (configure tau, sigma, profile axis, ...).
  GradientClassifier<pcl::PointXYZ, PointXYZSemantic>& classifier() { return classifier_; }

  /// Classifies, reduces and registers one scan (sensor frame) given its initial pose guess
  /// (odometry, map frame). Returns its record. Throws InputError for an empty scan or one
  /// without finite points.
  const ScanRecord& addScan(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& scan,
                            const Eigen::Isometry3d& initial_pose, const std::string& name = "");
  /// Global relaxation with pcl::registration::LUM over all overlapping scan pairs, if
  /// enabled. The edges are pairSameLabel's: each point's nearest point of its own label in
  /// the other scan within relaxation_pair_distance (exact search, artefacts never paired).
  /// Returns the mean pose change it made (m), 0 when disabled.
  double finish();

  std::size_t size() const { return records_.size(); }
  const std::vector<ScanRecord>& getRecords() const { return records_; }
  std::vector<Eigen::Isometry3d> getPoses() const;
  /// The labelled scan (full resolution, sensor frame) of scan i.
  const LabelledCloud& getLabelledScan(std::size_t i) const { return labelled_[i]; }
  /// All scans at full resolution in the map frame, labelled and coloured.
  LabelledCloud::Ptr buildMap() const;
  /// Total registration time over all scans (ms), and iterations.
  double getTotalRegistrationMs() const;
  int getTotalIterations() const;

private:
  Options options_;
  GradientClassifier<pcl::PointXYZ, PointXYZSemantic> classifier_;
  LabelPreservingReduction reduction_;
  Icp icp_;
  std::vector<ScanRecord> records_;
  std::vector<LabelledCloud> labelled_;  ///< full resolution, sensor frame
  std::vector<LabelledCloud::Ptr> reduced_; ///< matching points, sensor frame
  LabelledCloud::Ptr metascan_;          ///< reduced points of all registered scans, map frame
};
} // namespace pcl_semantic
