#pragma once

#include <pcl_semantic/registration/icp_core.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

namespace pcl_semantic
{
template <typename Scalar>
RegistrationResult
IcpCore<Scalar>::align(const Pairer& pair, const Estimator& estimate_transform,
                       BeslMcKayAcceleration<Scalar> acceleration, const Matrix4& guess, Matrix4& estimate,
                       const Callbacks& callbacks) const
{
  convergence.validate();
  source_subset.validate();
  const ConvergenceRule subset_rule = source_subset.subsetRule(convergence);
  RegistrationResult result;
  State state;
  estimate = guess;
  acceleration.start(guess);
  ConvergenceRule::Change change;
  bool have_change = false;
  state.subset = pairing.indices && source_subset.subset(*pairing.indices, state.subset_indices);
  int iteration = 0;
  for (; iteration < max_iterations; ++iteration) {
    const std::size_t step = schedule.stepAt(iteration, state.step);
    if (step != state.step) {
      state.step = step;
      state.previous_mse = ConvergenceRule::kNoMse;
    }
    const PairingQuery query = queryFor(state);
    const Stopwatch search_start;
    LabelPairs pairs = pair(estimate.template cast<float>(), query);
    const double search_ms = search_start.elapsedMs();
    if (callbacks.reject)
      callbacks.reject(estimate, pairs);
    double mse = 0.0;
    result.per_iteration.push_back(statistics(pairs, query, state.subset, search_ms, mse));
    result.subset_iterations += state.subset ? 1 : 0;
    result.search_ms += search_ms;
    state.cache_queries += pairs.cache_queries;
    state.cache_hits += pairs.cache_hits;
    const std::size_t needed = std::max<std::size_t>(3, min_pairs);
    if (pairs.pairs.size() < needed) {
      result.stop = StopReason::TooFewPairs;
      result.stop_reason = tooFewPairsReason(pairs.pairs.size(), needed, query.max_distance, iteration);
      ++iteration;
      break;
    }

    // Total transform from the ORIGINAL source points to their partners (eq. 2).
    Matrix4 updated;
    const Stopwatch estimation_start;
    estimate_transform(pairs.pairs, estimate, query.max_distance, updated);
    result.estimation_ms += estimation_start.elapsedMs();
    const Matrix4 increment = updated * estimate.inverse();
    estimate = acceleration.update(updated);
    if (callbacks.observe)
      callbacks.observe(estimate, pairs.pairs);

    change = ConvergenceRule::measure(increment, mse, state.previous_mse);
    have_change = true;
    // The subset's looser rule only ends the subset phase: the steps before the last advance
    // as they would with all points.
    const bool last_step = schedule.isLast(state.step);
    const ConvergenceRule& rule = state.subset && last_step ? subset_rule : convergence;
    const auto verdict = rule.check(change, last_step);
    state.previous_mse = mse;
    if (verdict == ConvergenceRule::Verdict::Converged && state.subset) {
      // The subset has found the way: all points set the answer.
      state.subset = false;
      std::vector<KdNearestHint>().swap(state.subset_hints); // freed before all points' hints
      state.previous_mse = ConvergenceRule::kNoMse;
      acceleration.restart();
      continue;
    }
    if (verdict == ConvergenceRule::Verdict::Converged && exact_refinement && !state.refining &&
        search_mode != IcpSearchMode::Exact) {
      // Approximate answers are the true nearest point only ~3 times in 4: finish with exact
      // search from the approximate solution.
      state.refining = true;
      state.previous_mse = ConvergenceRule::kNoMse;
      acceleration.restart();
      continue;
    }
    if (verdict == ConvergenceRule::Verdict::Converged) {
      result.converged = true;
      result.stop = StopReason::Converged;
      result.stop_reason = state.refining ? "converged (exact refinement)" : "converged";
      ++iteration;
      break;
    }
    if (verdict == ConvergenceRule::Verdict::Advance) {
      ++state.step; // the coarse d_max did its job: tighten now
      state.previous_mse = ConvergenceRule::kNoMse;
    }
  }
  if (have_change) {
    result.last_translation_change = change.translation;
    result.last_rotation_change = change.rotation;
    result.last_relative_mse_change =
        change.previous_mse > 0 && change.previous_mse != ConvergenceRule::kNoMse ? change.mse_change / change.previous_mse
                                                                                  : std::numeric_limits<double>::quiet_NaN();
  }
  if (result.stop == StopReason::IterationCap)
    result.stop_reason = iterationCapReason(state, have_change ? &change : nullptr);
  summarise(result, iteration, state);
  return result;
}

template <typename Scalar>
std::string
IcpCore<Scalar>::tooFewPairsReason(std::size_t pairs, std::size_t needed, double max_distance, int iteration)
{
  char buf[256];
  std::snprintf(buf, sizeof(buf),
                "too few pairs: %zu within d_max %.3g m at iteration %d, at least %zu needed (%s)", pairs,
                max_distance, iteration + 1, needed,
                iteration == 0 ? "the guess is further off than d_max, or the scans do not overlap"
                               : "the estimate moved away from the overlap");
  return buf;
}

template <typename Scalar>
std::string
IcpCore<Scalar>::iterationCapReason(const State& state, const ConvergenceRule::Change* change) const
{
  char buf[256];
  std::snprintf(buf, sizeof(buf), "iteration cap (%d iterations)", max_iterations);
  std::string text = buf;
  if (!schedule.isLast(state.step)) {
    std::snprintf(buf, sizeof(buf), " before the last d_max: at step %zu of %zu (d_max %.3g m), the final %.3g m "
                  "was never used", state.step + 1, schedule.size(), schedule.maxDistance(state.step),
                  schedule.finalMaxDistance());
    return text + buf;
  }
  if (!change)
    return text;
  return text + ", still moving: " + convergence.describe(*change) +
         (state.refining ? " (in the exact-search refinement)" : "");
}

template <typename Scalar>
PairingQuery
IcpCore<Scalar>::queryFor(State& state) const
{
  PairingQuery query = pairing;
  query.max_distance = schedule.maxDistance(state.step);
  const bool exact = search_mode == IcpSearchMode::Exact || state.refining;
  query.mode = exact ? KdSearchMode::Exact : KdSearchMode::Approximate;
  query.leaf_hints = nullptr;
  const bool cached = search_mode == IcpSearchMode::Cached && !state.refining;
  query.nearest_hints = cached ? (state.subset ? &state.subset_hints : &state.nearest_hints) : nullptr;
  if (state.subset)
    query.indices = &state.subset_indices;
  return query;
}

template <typename Scalar>
RegistrationIteration
IcpCore<Scalar>::statistics(const LabelPairs& pairs, const PairingQuery& query, bool subset, double search_ms,
                            double& mse)
{
  RegistrationIteration stats;
  stats.max_distance = query.max_distance;
  stats.subset = subset;
  stats.exact_search = query.mode == KdSearchMode::Exact;
  stats.search_ms = search_ms;
  stats.pairs = pairs.pairs.size();
  stats.pairs_per_label = pairs.per_label;
  double sum_sq = 0.0, close_sum_sq = 0.0;
  constexpr double close_sq = RegistrationIteration::kCloseDistance * RegistrationIteration::kCloseDistance;
  for (const auto& c : pairs.pairs) {
    sum_sq += c.distance;
    if (c.distance <= close_sq) {
      close_sum_sq += c.distance;
      ++stats.close_pairs;
    }
  }
  mse = pairs.pairs.empty() ? 0.0 : sum_sq / pairs.pairs.size(); // eq. (2) at pairing time
  stats.rms = std::sqrt(mse);
  stats.close_rms = stats.close_pairs ? std::sqrt(close_sum_sq / stats.close_pairs) : 0.0;
  return stats;
}

template <typename Scalar>
void
IcpCore<Scalar>::summarise(RegistrationResult& result, int iterations, const State& state)
{
  result.iterations = iterations;
  if (!result.per_iteration.empty()) {
    const auto& last = result.per_iteration.back();
    result.pairs = last.pairs;
    result.pairs_per_label = last.pairs_per_label;
    result.rms = last.rms;
    result.close_pairs = last.close_pairs;
    result.close_rms = last.close_rms;
  }
  result.cache_hit_rate = state.cache_queries ? double(state.cache_hits) / state.cache_queries : 0.0;
}
} // namespace pcl_semantic
