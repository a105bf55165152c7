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
  settings.convergence.validate();
  settings.source_subset.validate();
  const ConvergenceRule subset_rule = settings.source_subset.subsetRule(settings.convergence);
  RegistrationResult result;
  State state;
  estimate = guess;
  acceleration.start(guess);
  state.subset = indices && settings.source_subset.subset(*indices, state.subset_indices);
  const std::size_t needed = std::max<std::size_t>(3, settings.min_pairs);
  int iteration = 0;
  for (; iteration < settings.max_iterations; ++iteration) {
    enterStep(state, settings.schedule.stepAt(iteration, state.step));
    const PairingQuery query = queryFor(state);
    const Stopwatch search_start;
    LabelPairs pairs = pair(estimate.template cast<float>(), query);
    const double search_ms = search_start.elapsedMs();
    if (callbacks.reject)
      callbacks.reject(estimate, pairs);
    const double mse = record(result, state, pairs, query, search_ms);
    if (pairs.pairs.size() < needed) {
      result.stop = StopReason::TooFewPairs;
      result.stop_reason = tooFewPairsReason(pairs.pairs.size(), needed, query.max_distance, iteration);
      ++iteration;
      break;
    }
    const Matrix4 increment = estimateStep(estimate_transform, pairs, query, acceleration, estimate, result);
    if (callbacks.observe)
      callbacks.observe(estimate, pairs.pairs);
    state.change = ConvergenceRule::measure(increment, mse, state.previous_mse);
    state.have_change = true;
    if (decide(state, mse, subset_rule, acceleration) == Next::Stop) {
      result.converged = true;
      result.stop = StopReason::Converged;
      result.stop_reason = "converged";
      ++iteration;
      break;
    }
  }
  summarise(result, iteration, state);
  return result;
}

template <typename Scalar>
void
IcpCore<Scalar>::enterStep(State& state, std::size_t step)
{
  if (step == state.step)
    return;
  state.step = step;
  state.previous_mse = ConvergenceRule::kNoMse;
}

template <typename Scalar>
PairingQuery
IcpCore<Scalar>::queryFor(State& state) const
{
  PairingQuery query;
  query.indices = state.subset ? &state.subset_indices : indices;
  query.match_artefacts = settings.match_artefacts;
  query.threads = settings.threads;
  query.max_distance = settings.schedule.maxDistance(state.step);
  const bool exact = settings.search_mode == IcpSearchMode::Exact;
  query.mode = exact ? KdSearchMode::Exact : KdSearchMode::Approximate;
  query.nearest_hints = exact ? nullptr : state.subset ? &state.subset_hints : &state.nearest_hints;
  return query;
}

template <typename Scalar>
double
IcpCore<Scalar>::record(RegistrationResult& result, State& state, const LabelPairs& pairs, const PairingQuery& query,
                        double search_ms)
{
  double mse = 0.0;
  result.per_iteration.push_back(statistics(pairs, query, state.subset, search_ms, mse));
  result.subset_iterations += state.subset ? 1 : 0;
  result.search_ms += search_ms;
  state.cache_queries += pairs.cache_queries;
  state.cache_hits += pairs.cache_hits;
  return mse;
}

template <typename Scalar>
typename IcpCore<Scalar>::Matrix4
IcpCore<Scalar>::estimateStep(const Estimator& estimate_transform, const LabelPairs& pairs, const PairingQuery& query,
                              BeslMcKayAcceleration<Scalar>& acceleration, Matrix4& estimate,
                              RegistrationResult& result) const
{
  // Total transform from the ORIGINAL source points to their partners (eq. 2).
  Matrix4 updated;
  const Stopwatch estimation_start;
  estimate_transform(pairs.pairs, estimate, query.max_distance, updated);
  result.estimation_ms += estimation_start.elapsedMs();
  const Matrix4 increment = updated * estimate.inverse();
  estimate = acceleration.update(updated);
  return increment;
}

template <typename Scalar>
typename IcpCore<Scalar>::Next
IcpCore<Scalar>::decide(State& state, double mse, const ConvergenceRule& subset_rule,
                        BeslMcKayAcceleration<Scalar>& acceleration) const
{
  // The subset's looser rule only ends the subset phase: the steps before the last advance
  // as they would with all points.
  const bool last_step = settings.schedule.isLast(state.step);
  const ConvergenceRule& rule = state.subset && last_step ? subset_rule : settings.convergence;
  const auto verdict = rule.check(state.change, last_step);
  state.previous_mse = mse;
  if (verdict == ConvergenceRule::Verdict::Converged && state.subset) {
    // The subset has found the way: all points set the answer.
    state.subset = false;
    std::vector<KdNearestHint>().swap(state.subset_hints); // freed before all points' hints
    state.previous_mse = ConvergenceRule::kNoMse;
    acceleration.restart();
    return Next::AllPoints;
  }
  if (verdict == ConvergenceRule::Verdict::Converged)
    return Next::Stop;
  if (verdict == ConvergenceRule::Verdict::Advance) {
    ++state.step; // the coarse d_max did its job: tighten now
    state.previous_mse = ConvergenceRule::kNoMse;
  }
  return Next::Iterate;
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
IcpCore<Scalar>::iterationCapReason(const State& state) const
{
  const DistanceSchedule& schedule = settings.schedule;
  char buf[256];
  std::snprintf(buf, sizeof(buf), "iteration cap (%d iterations)", settings.max_iterations);
  std::string text = buf;
  if (!schedule.isLast(state.step)) {
    std::snprintf(buf, sizeof(buf), " before the last d_max: at step %zu of %zu (d_max %.3g m), the final %.3g m "
                  "was never used", state.step + 1, schedule.size(), schedule.maxDistance(state.step),
                  schedule.finalMaxDistance());
    return text + buf;
  }
  if (!state.have_change)
    return text;
  return text + ", still moving: " + settings.convergence.describe(state.change);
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
IcpCore<Scalar>::summarise(RegistrationResult& result, int iterations, const State& state) const
{
  if (state.have_change) {
    const ConvergenceRule::Change& change = state.change;
    result.last_translation_change = change.translation;
    result.last_rotation_change = change.rotation;
    result.last_relative_mse_change = change.previous_mse > 0 && change.previous_mse != ConvergenceRule::kNoMse
                                          ? change.mse_change / change.previous_mse
                                          : std::numeric_limits<double>::quiet_NaN();
  }
  if (result.stop == StopReason::IterationCap)
    result.stop_reason = iterationCapReason(state);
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
