#include <pcl_semantic/io/uos_sensor.h>
#include <pcl_semantic/common/median.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <utility>

namespace pcl_semantic
{
namespace
{
constexpr double kRadToDeg = 180.0 / M_PI;
/// Consecutive angles above this are line or profile breaks, never one beam step.
constexpr double kMaxStepDeg = 10.0;

/// Angle (degrees) between a − c and b − c; NaN if either is too close to c.
double
angleSeenFrom(const Eigen::Vector3d& c, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double min_distance)
{
  const Eigen::Vector3d u = a - c, v = b - c;
  if (u.norm() < min_distance || v.norm() < min_distance)
    return std::numeric_limits<double>::quiet_NaN();
  return std::atan2(u.cross(v).norm(), u.dot(v)) * kRadToDeg;  // accurate for small angles too
}

/// Score of one candidate height: s / Δ (see the header); also Δ and the single-step count.
struct Score
{
  double value = std::numeric_limits<double>::infinity();
  double step = 0.0;
  std::size_t single_steps = 0;
};

Score
scoreHeight(const std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>>& pairs, double height,
            const UosSensorOptions& options)
{
  const Eigen::Vector3d c(0.0, height, 0.0);
  std::vector<double> angles;
  angles.reserve(pairs.size());
  for (const auto& [a, b] : pairs) {
    const double angle = angleSeenFrom(c, a, b, options.min_distance_cm);
    if (angle > 0.0 && angle < kMaxStepDeg)
      angles.push_back(angle);
  }
  Score score;
  if (angles.empty())
    return score;
  score.step = median(angles);
  std::vector<double> deviations;
  for (double angle : angles)
    if (angle >= 0.5 * score.step && angle <= 1.5 * score.step)
      deviations.push_back(std::abs(angle - score.step));
  score.single_steps = deviations.size();
  score.value = median(deviations) / score.step;
  return score;
}

/// Consecutive point pairs with a return each, every stride-th one so at most max_pairs.
std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>>
scoredPairs(const std::vector<Eigen::Vector3d>& points, const UosSensorOptions& options)
{
  auto valid = [&](const Eigen::Vector3d& p) { return p.norm() > 0.0 && p.norm() < options.max_range_cm; };
  const std::size_t candidates = points.size() > 1 ? points.size() - 1 : 0;
  const std::size_t stride = std::max<std::size_t>(1, (candidates + options.max_pairs - 1) / options.max_pairs);
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> pairs;
  for (std::size_t k = 0; k + 1 < points.size(); k += stride)
    if (valid(points[k]) && valid(points[k + 1]))
      pairs.emplace_back(points[k], points[k + 1]);
  return pairs;
}

/// Runs of at least 5 consecutive single steps seen from the centre: the profiles (fans).
std::size_t
countProfiles(const std::vector<Eigen::Vector3d>& points, double height, double step, const UosSensorOptions& options)
{
  const Eigen::Vector3d c(0.0, height, 0.0);
  std::size_t profiles = 0, run = 0;
  for (std::size_t k = 0; k + 1 < points.size(); ++k) {
    const double angle = angleSeenFrom(c, points[k], points[k + 1], options.min_distance_cm);
    const bool single = angle >= 0.5 * step && angle <= 1.5 * step;
    run = single ? run + 1 : 0;
    profiles += run == 5 ? 1 : 0;
  }
  return profiles;
}

std::string
formatted(const char* format, double a, double b = 0.0)
{
  char text[160];
  std::snprintf(text, sizeof text, format, a, b);
  return text;
}
} // namespace

UosSensorEstimate
estimateUosSensorHeight(const std::vector<Eigen::Vector3d>& points_cm, const UosSensorOptions& options)
{
  UosSensorEstimate estimate;
  const auto pairs = scoredPairs(points_cm, options);
  // Coarse pass over the whole range, then a fine pass around its best height.
  std::vector<double> coarse_scores;
  double best_height = options.min_height_cm;
  Score best;
  const int coarse_count = static_cast<int>(std::floor((options.max_height_cm - options.min_height_cm) / options.coarse_step_cm)) + 1;
  int best_index = 0;
  for (int i = 0; i < coarse_count; ++i) {
    const double height = options.min_height_cm + i * options.coarse_step_cm;
    const Score score = scoreHeight(pairs, height, options);
    coarse_scores.push_back(score.value);
    if (score.value < best.value) {
      best = score;
      best_height = height;
      best_index = i;
    }
  }
  const double coarse_best = best_height;
  for (double offset = -options.coarse_step_cm; offset <= options.coarse_step_cm + 1e-9; offset += options.fine_step_cm) {
    const Score score = scoreHeight(pairs, coarse_best + offset, options);
    if (score.value < best.value) {
      best = score;
      best_height = coarse_best + offset;
    }
  }
  estimate.height_cm = best_height;
  estimate.step_deg = best.step;
  estimate.relative_spread = best.value;
  estimate.pairs = best.single_steps;
  const double median_score = median(coarse_scores);
  estimate.contrast = std::isfinite(median_score) && median_score > 0.0 ? best.value / median_score : 1.0;
  if (best.single_steps < options.min_pairs)
    estimate.reason = formatted("only %.0f consecutive points one beam step apart", double(best.single_steps));
  else if (best.value > options.max_relative_spread)
    estimate.reason = formatted("no centre from which the beams are one fixed step apart (spread %.2f of the step)", best.value);
  else if (estimate.contrast > options.max_contrast)
    estimate.reason = formatted("the best height (%.0f cm) is hardly better than the others (%.2f of their median spread)", best_height, estimate.contrast);
  else if (best_index == 0 || best_index == coarse_count - 1)
    estimate.reason = formatted("the best height (%.0f cm) is at the edge of the searched range", best_height);
  estimate.found = estimate.reason.empty();
  if (estimate.found)
    estimate.profiles = countProfiles(points_cm, best_height, best.step, options);
  return estimate;
}

UosFolderSensor
combineUosSensorEstimates(const std::vector<UosSensorEstimate>& scans, double max_spread_cm)
{
  UosFolderSensor folder;
  folder.scans_examined = scans.size();
  std::vector<double> heights;
  for (const auto& scan : scans)
    if (scan.found) {
      heights.push_back(scan.height_cm);
      folder.profiles += scan.profiles;
    }
  folder.scans_found = heights.size();
  if (heights.empty() || 2 * heights.size() < scans.size()) {
    folder.reason = "only " + std::to_string(heights.size()) + " of " + std::to_string(scans.size()) +
                    " scans show where their beams converge";
    return folder;
  }
  const double height = median(heights);
  std::vector<double> deviations;
  for (double h : heights)
    deviations.push_back(std::abs(h - height));
  folder.spread_cm = median(deviations);
  if (folder.spread_cm > max_spread_cm) {
    folder.reason = formatted("the scans disagree on the height (median %.1f cm, deviation %.1f cm)", height, folder.spread_cm);
    return folder;
  }
  folder.found = true;
  folder.position = Eigen::Vector3d(0.0, 0.0, 0.01 * height);  // 3DTK y (cm) = project z (m)
  return folder;
}
} // namespace pcl_semantic
