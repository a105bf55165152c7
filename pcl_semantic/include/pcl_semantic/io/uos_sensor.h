#pragma once
/// \file uos_sensor.h
/// Where the scanner sits in a 3DTK uos scan whose points are not given in the scanner's frame.
///
/// Some 3DTK sets (Hannover1) give their points in a frame whose origin lies on the ground under
/// the robot, not at the scanner, so the viewpoint the classifiers and the ICP's back-face test
/// read (a cloud's sensor_origin_, a PCD's VIEWPOINT) would be wrong at (0,0,0).
///
/// How the estimate works: a 2D laser fires its beams at a fixed angular step Δ from one centre.
/// Consecutive points of the file are (mostly) neighbouring beams of one fan, so seen from the
/// true centre c the angle between p_k − c and p_{k+1} − c is Δ (or a multiple where returns are
/// missing), whatever the ranges, since range noise lies along the ray. Seen from any other
/// point the angles scatter. So for candidate centres c = (0, h, 0) (3DTK frame: h up, the
/// points' origin's vertical) the score is the relative spread of the single steps:
///     Δ(h) = median of the consecutive angles below 10°,
///     s(h) = median |angle − Δ(h)| over the angles within [0.5 Δ, 1.5 Δ], score = s / Δ,
/// searched on a coarse grid of heights, then refined around the best. This works for a
/// pitching scanner (fans in tilted planes through the pitch axis) as for a yawing one
/// (vertical fans turned about the vertical axis), as both fire from the centre. The
/// horizontal position is taken as the points' origin's: the scanner's axis stands on it.
///
/// It refuses to guess (found = false, with the reason) when the evidence is weak: too few
/// single steps, the best score not sharp (> max_relative_spread: neighbouring beams are not
/// one fixed step apart from anywhere), not clearly better than the other heights (contrast),
/// or the best height at the edge of the searched range. Over a folder, the median of the
/// scans' heights is used if most scans found one and they agree.

#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

namespace pcl_semantic
{
/// Parameters of estimateUosSensorHeight() (3DTK units: cm).
struct UosSensorOptions
{
  double min_height_cm = -200.0;  ///< searched heights of the centre above the points' origin
  double max_height_cm = 400.0;
  double coarse_step_cm = 5.0;    ///< first pass; then refined ±coarse_step_cm in fine steps
  double fine_step_cm = 0.5;
  double max_range_cm = 3275.0;   ///< no-return value, as UosReadOptions::max_range_cm
  double min_distance_cm = 20.0;  ///< points this close to the centre (the robot) are left out
  std::size_t max_pairs = 20000;  ///< pairs scored per candidate (evenly strided beyond that)
  std::size_t min_pairs = 200;    ///< fewer single steps than this: no estimate
  double max_relative_spread = 0.1;  ///< best s / Δ above this: no estimate
  double max_contrast = 0.5;      ///< best score above this times the median score: no estimate
};

/// The centre of one scan's fans, or why it was not found.
struct UosSensorEstimate
{
  bool found = false;
  double height_cm = 0.0;        ///< centre above the points' origin (3DTK y), cm
  double step_deg = 0.0;         ///< beam step Δ seen from there
  double relative_spread = 0.0;  ///< s / Δ at the best height
  double contrast = 0.0;         ///< best score / median score over the searched heights
  std::size_t pairs = 0;         ///< consecutive pairs one step apart from the best centre
  std::size_t profiles = 0;      ///< runs of at least 5 consecutive single steps (fans, profiles)
  std::string reason;            ///< why not found (empty if found)
};

/// Estimates the scanner's height from the points of one .3d file (3DTK frame, cm, file order,
/// as readUosPoints() returns them).
UosSensorEstimate
estimateUosSensorHeight(const std::vector<Eigen::Vector3d>& points_cm,
                        const UosSensorOptions& options = UosSensorOptions());

/// The scanner position over a folder of scans, or why none is given.
struct UosFolderSensor
{
  bool found = false;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< project frame, metres: (0, 0, height)
  std::size_t scans_examined = 0, scans_found = 0;
  std::size_t profiles = 0;      ///< profiles of the scans that found a height
  double spread_cm = 0.0;        ///< median absolute deviation of their heights
  std::string reason;            ///< why not found (empty if found)
};

/// The median height of the scans that found one, if at least half of them did and their
/// heights agree (median absolute deviation ≤ max_spread_cm).
UosFolderSensor
combineUosSensorEstimates(const std::vector<UosSensorEstimate>& scans, double max_spread_cm = 5.0);
} // namespace pcl_semantic
