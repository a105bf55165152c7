#include <pcl_semantic/mapping/adaptive_threshold.h>
#include <pcl_semantic/mapping/detail/step_check.h>

#include <algorithm>
#include <sstream>

namespace pcl_semantic
{
std::string
StepCheck::fixed(double v, int digits)
{
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}

std::vector<std::string>
StepCheck::doubts(const RegistrationResult& r, const std::string& name) const
{
  std::vector<std::string> doubts;
  const double overlap = r.source_points ? double(r.pairs) / r.source_points : 0.0;
  if (!r.converged)
    doubts.push_back(name + ": registration did not converge (" + r.stop_reason + ")");
  if (r.pairs < limits_.min_pairs)
    doubts.push_back(name + ": only " + std::to_string(r.pairs) + " point pairs");
  // The pairs within 5 cm: comparable whatever the final d_max (0.25 m for the plane metric
  // takes in pairs up to 25 cm apart, whose RMS is larger for a good match).
  if (r.close_rms > limits_.max_rms)
    doubts.push_back(name + ": large residual, RMS " + fixed(r.close_rms * 100, 1) + " cm (pairs within 5 cm)");
  if (overlap < limits_.min_overlap)
    doubts.push_back(name + ": overlap too small (" + fixed(overlap * 100, 0) + " % of the points paired)");
  return doubts;
}

std::string
StepCheck::poseJump(const StepAttempt& attempt, const Eigen::Isometry3d& start, double sigma, double median_range,
                    const std::string& name) const
{
  // Not the first d_max itself: a turn moves the far points beyond it while the near ones pair.
  const double plausible = std::max(attempt.first_max_distance, 3 * sigma);
  const double moved = AdaptiveThreshold::modelError(start.inverse() * attempt.pose, median_range);
  if (!(moved > limits_.jump_factor * plausible))
    return std::string();
  return name + ": pose jump: the registration moved the scan " + fixed(moved, 2) +
         " m (at its median range) from its start, over " + fixed(limits_.jump_factor, 0) + "x the " +
         fixed(plausible, 2) + " m its start was expected to be off";
}

std::size_t
StepCheck::kept(const std::vector<StepAttempt>& attempts) const
{
  // Keep the most consistent: the largest share within 5 cm, trusted before doubtful at equal
  // shares. Not trusted first: in the simulated corridor, which repeats along its axis, a wide
  // retry can converge after sliding along it. So a retry must beat the first try by
  // Retry::margin: shares a point in a thousand higher were such slides there.
  const auto score = [&](std::size_t i) { return attempts[i].close_share + (i == 0 ? limits_.margin : 0.0); };
  std::size_t best = 0;
  for (std::size_t i = 1; i < attempts.size(); ++i) {
    const bool trusted_tie = score(i) == score(best) && attempts[i].doubts.empty();
    if (score(i) > score(best) || trusted_tie)
      best = i;
  }
  return best;
}
} // namespace pcl_semantic
