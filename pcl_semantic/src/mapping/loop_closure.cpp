#include <pcl_semantic/mapping/loop_closure.h>

#include <algorithm>

namespace pcl_semantic
{
std::vector<LoopClosure::Candidate>
LoopClosure::find(const std::vector<Eigen::Isometry3d>& poses, const Options& options)
{
  std::vector<Candidate> candidates;
  if (!options.enabled || options.min_scans_apart < 1)
    return candidates;
  // path[i]: metres travelled from scan 0 to scan i.
  std::vector<double> path(poses.size(), 0.0);
  for (std::size_t i = 1; i < poses.size(); ++i)
    path[i] = path[i - 1] + (poses[i].translation() - poses[i - 1].translation()).norm();
  const std::size_t apart = static_cast<std::size_t>(options.min_scans_apart);
  for (std::size_t newer = apart; newer < poses.size(); ++newer) {
    Candidate best;
    bool found = false;
    for (std::size_t older = 0; older + apart <= newer; ++older) {
      const double travelled = path[newer] - path[older];
      const double radius =
          std::clamp(options.drift_share * travelled, options.min_radius, options.max_radius);
      const double distance = (poses[newer].translation() - poses[older].translation()).norm();
      // The nearest older scan within its radius; a scan that never moved away is no loop.
      if (distance <= radius && travelled > 2.0 * radius && (!found || distance < best.distance)) {
        best = {older, newer, distance, radius, travelled};
        found = true;
      }
    }
    if (found)
      candidates.push_back(best);
  }
  return candidates;
}
} // namespace pcl_semantic
