#pragma once

#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/classification/gradient_classifier.h>

#include <cmath>
#include <string>
#include <vector>

namespace pcl_semantic
{
template <typename PointIn, typename PointOut>
void
GradientClassifier<PointIn, PointOut>::setTau(double tau)
{
  if (!(tau > 0.0 && tau < M_PI / 2.0))
    throw InputError("GradientClassifier: tau must lie in (0, 90) degrees, got " +
                     std::to_string(tau * 180.0 / M_PI));
  tau_ = tau;
}

template <typename PointIn, typename PointOut>
void
GradientClassifier<PointIn, PointOut>::setSigma(double sigma)
{
  if (!(sigma > 0.0 && sigma < 10.0))
    throw InputError("GradientClassifier: sigma must lie in (0, 10) m, got " + std::to_string(sigma));
  min_distance_ = 2.0 * sigma; // d_min = 2σ (paper, section 2)
}

template <typename PointIn, typename PointOut>
void
GradientClassifier<PointIn, PointOut>::setMinDistance(double d_min)
{
  if (!(d_min > 0.0 && d_min < 20.0))
    throw InputError("GradientClassifier: d_min must lie in (0, 20) m, got " + std::to_string(d_min));
  min_distance_ = d_min;
}

template <typename PointIn, typename PointOut>
void
GradientClassifier<PointIn, PointOut>::setJumpEdgeThreshold(double jump_abs, double jump_rel)
{
  if (!(jump_abs >= 0.0 && std::isfinite(jump_abs)) || !(jump_rel >= 0.0 && std::isfinite(jump_rel)))
    throw InputError("GradientClassifier: jump-edge thresholds must be finite and >= 0");
  jump_abs_ = jump_abs;
  jump_rel_ = jump_rel;
}

template <typename PointIn, typename PointOut>
void
GradientClassifier<PointIn, PointOut>::setArtefactRegion(double radius, double z_min, double z_max)
{
  if (!(radius > 0.0 && std::isfinite(radius)) || !(z_min < z_max) || !std::isfinite(z_min) ||
      !std::isfinite(z_max))
    throw InputError("GradientClassifier: artefact region needs radius > 0 and z_min < z_max");
  artefact_radius_ = radius;
  artefact_z_min_ = z_min;
  artefact_z_max_ = z_max;
}

template <typename PointIn, typename PointOut>
double
GradientClassifier<PointIn, PointOut>::gradientAngle(double dz, double dr)
{
  double alpha = std::atan2(dz, dr); // (−π, π]
  if (alpha < -M_PI / 2.0)
    alpha += 2.0 * M_PI; // into [−π/2, 3π/2)
  return alpha;
}

template <typename PointIn, typename PointOut>
SemanticLabel
GradientClassifier<PointIn, PointOut>::labelFromGradient(double alpha, double tau)
{
  if (alpha < tau)
    return SemanticLabel::Floor; // α < τ
  if (alpha <= M_PI - tau)
    return SemanticLabel::Object; // τ ≤ α ≤ π − τ
  return SemanticLabel::Ceiling; // α > π − τ
}

template <typename PointIn, typename PointOut>
void
GradientClassifier<PointIn, PointOut>::filter(PointCloudOut& output)
{
  if (!input_)
    throw InputError("GradientClassifier: no input cloud set");
  if (input_->empty())
    throw InputError("GradientClassifier: the input cloud is empty");
  if (!input_->isOrganized())
    throw InputError("GradientClassifier: the input cloud is unorganized (height 1, " +
                     std::to_string(input_->size()) +
                     " points); it needs the organized profile layout (see pcl_semantic_convert)");
  const PointCloudIn& in = *input_;
  const int width = static_cast<int>(in.width);
  const int height = static_cast<int>(in.height);
  const bool by_columns = profile_axis_ == ProfileAxis::Columns;
  const int num_profiles = by_columns ? width : height;
  const int profile_length = by_columns ? height : width;

  output.header = in.header;
  output.width = in.width;
  output.height = in.height;
  output.is_dense = in.is_dense;
  output.sensor_origin_ = in.sensor_origin_;
  output.sensor_orientation_ = in.sensor_orientation_;
  output.resize(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    PointOut& p = output[i];
    p.x = in[i].x;
    p.y = in[i].y;
    p.z = in[i].z;
    setSemanticLabel(p, SemanticLabel::Unknown);
  }

  const double d_min_sq = min_distance_ * min_distance_;
  const double r_art_sq = artefact_radius_ * artefact_radius_;

#pragma omp parallel
  {
    // The valid, non-artefact points of one profile, bottom-up.
    std::vector<int> cloud_index, position, segment_start, segment_end;
    std::vector<double> r, z, smoothed_r, smoothed_z;
#pragma omp for schedule(static)
    for (int profile = 0; profile < num_profiles; ++profile) {
      cloud_index.clear(); position.clear(); r.clear(); z.clear();
      for (int j = 0; j < profile_length; ++j) {
        const int along = index_grows_up_ ? j : profile_length - 1 - j;
        const int idx = by_columns ? along * width + profile : profile * width + along;
        const PointIn& p = in[idx];
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
          continue;
        const double rr = std::sqrt(double(p.x) * p.x + double(p.y) * p.y); // cylindrical r
        if (artefact_enabled_ && rr * rr <= r_art_sq && p.z >= artefact_z_min_ &&
            p.z <= artefact_z_max_) {
          setSemanticLabel(output[idx], SemanticLabel::Artefact);
          continue;
        }
        cloud_index.push_back(idx);
        position.push_back(j);
        r.push_back(rr);
        z.push_back(p.z);
      }
      const int n = static_cast<int>(cloud_index.size());
      // Jump-edge segmentation: split where consecutive points are farther apart than the
      // range-relative allowance.
      segment_start.assign(n, 0);
      segment_end.assign(n, n - 1);
      for (int m = 1; m < n; ++m) {
        const PointIn& a = in[cloud_index[m - 1]];
        const PointIn& b = in[cloud_index[m]];
        const double gap = std::sqrt(double(a.x - b.x) * (a.x - b.x) + double(a.y - b.y) * (a.y - b.y) +
                                     double(a.z - b.z) * (a.z - b.z));
        const double range = std::min(a.getVector3fMap().norm(), b.getVector3fMap().norm());
        const int steps = position[m] - position[m - 1];
        const bool jump = gap > jump_abs_ + jump_rel_ * range * steps;
        segment_start[m] = jump ? m : segment_start[m - 1];
      }
      for (int m = n - 2; m >= 0; --m)
        segment_end[m] = (segment_start[m + 1] == segment_start[m]) ? segment_end[m + 1] : m;

      // Central mode: range noise lies along each ray, the beam angles are exact, so average
      // the range over ±smoothing_ neighbours of one segment and keep each point's direction.
      if (mode_ == Mode::Central && smoothing_ > 0 && n > 2) {
        smoothed_r.resize(n);
        smoothed_z.resize(n);
        for (int m = 0; m < n; ++m) {
          const int lo = std::max(segment_start[m], m - smoothing_);
          const int hi = std::min(segment_end[m], m + smoothing_);
          double sum = 0.0;
          for (int q = lo; q <= hi; ++q)
            sum += std::sqrt(r[q] * r[q] + z[q] * z[q]);
          const double range = std::sqrt(r[m] * r[m] + z[m] * z[m]);
          const double scale = range > 0 ? (sum / (hi - lo + 1)) / range : 1.0;
          smoothed_r[m] = r[m] * scale;
          smoothed_z[m] = z[m] * scale;
        }
        r.swap(smoothed_r);
        z.swap(smoothed_z);
      }

      // Nearest partner below / above p_m (same segment) farther than sqrt(limit_sq) in (r, z).
      auto partnerBelow = [&](int m, double limit_sq) {
        int k = m - 1;
        while (k >= segment_start[m] && (r[m] - r[k]) * (r[m] - r[k]) + (z[m] - z[k]) * (z[m] - z[k]) <= limit_sq)
          --k;
        return k >= segment_start[m] ? k : -1;
      };
      auto partnerAbove = [&](int m, double limit_sq) {
        int k = m + 1;
        while (k <= segment_end[m] && (r[m] - r[k]) * (r[m] - r[k]) + (z[m] - z[k]) * (z[m] - z[k]) <= limit_sq)
          ++k;
        return k <= segment_end[m] ? k : -1;
      };
      // tan α = (z_upper − z_lower) / (r_upper − r_lower)
      auto slopeLabel = [&](int lower, int upper) {
        return labelFromGradient(gradientAngle(z[upper] - z[lower], r[upper] - r[lower]), tau_);
      };
      for (int m = 0; m < n; ++m) {
        SemanticLabel label;
        if (mode_ == Mode::Paper) {
          // k: the smallest step back with sqrt(Δr² + Δz²) > d_min; at a segment start, forward.
          const int below = partnerBelow(m, d_min_sq);
          const int above = below < 0 ? partnerAbove(m, d_min_sq) : -1;
          if (below >= 0)
            label = slopeLabel(below, m);
          else if (above >= 0)
            label = slopeLabel(m, above);
          else
            continue; // no partner beyond d_min in this segment: unknown
        }
        else {
          // Central: partners beyond 2·d_min on both sides (baseline ≥ 4·d_min).
          const int below = partnerBelow(m, 4.0 * d_min_sq);
          const int above = partnerAbove(m, 4.0 * d_min_sq);
          if (below >= 0 && above >= 0) {
            label = slopeLabel(below, above);
            const SemanticLabel label_below = slopeLabel(below, m), label_above = slopeLabel(m, above);
            if (label_below != label_above) {
              // Near an edge (floor/wall, wall/ceiling) the long baseline straddles it. The
              // point lies on the side that looks the same at half the scale (d_min).
              const int near_below = partnerBelow(m, d_min_sq), near_above = partnerAbove(m, d_min_sq);
              const bool below_straight = near_below >= 0 && slopeLabel(near_below, m) == label_below;
              const bool above_straight = near_above >= 0 && slopeLabel(m, near_above) == label_above;
              if (below_straight && !above_straight)
                label = label_below;
              else if (above_straight && !below_straight)
                label = label_above;
            }
          }
          else if (below >= 0)
            label = slopeLabel(below, m);
          else if (above >= 0)
            label = slopeLabel(m, above);
          else {
            // Short segment: fall back to the paper's partner beyond d_min.
            const int near_below = partnerBelow(m, d_min_sq), near_above = partnerAbove(m, d_min_sq);
            if (near_below >= 0 && near_above >= 0)
              label = slopeLabel(near_below, near_above);
            else if (near_below >= 0)
              label = slopeLabel(near_below, m);
            else if (near_above >= 0)
              label = slopeLabel(m, near_above);
            else
              continue; // no partner beyond d_min in this segment: unknown
          }
        }
        setSemanticLabel(output[cloud_index[m]], label);
      }
    }
  }

  label_counts_.fill(0);
  for (const auto& p : output)
    if (p.label < kNumLabels)
      ++label_counts_[p.label];
}
} // namespace pcl_semantic
