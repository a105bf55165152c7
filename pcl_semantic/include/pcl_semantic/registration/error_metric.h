#pragma once
/// \file error_metric.h
/// What the semantic ICP minimises: the paper's point-to-point distance or the distance to the
/// partner's surface.

#include <string>

namespace pcl_semantic
{
/// PointToPoint: E = 1/N Σ ‖m_i − (R d_i + t)‖² (eq. 2), closed form by SVD (Arun et al.);
/// the paper's, and what setPaperPreset uses.
/// PointToPlane: E = Σ w_i ρ(e_iᵀ Ω_i e_i), e_i = R d_i + t − m_i, where Ω_i weights the
/// partner's surface normal (LabelAwareNormals) and ρ is a robust kernel; one Gauss–Newton step
/// per iteration (PointToPlaneEstimation). Scans sampled differently (another pose, range noise
/// along the ray) have no point-to-point partners, but share surfaces.
enum class ErrorMetric
{
  PointToPoint,
  PointToPlane
};

/// "point-to-point" / "point-to-plane", as the tools' --metric flag spells them.
inline const char*
errorMetricName(ErrorMetric metric)
{
  return metric == ErrorMetric::PointToPlane ? "point-to-plane" : "point-to-point";
}

/// The metric a name spells; false for an unknown name.
inline bool
parseErrorMetric(const std::string& name, ErrorMetric& metric)
{
  if (name == "point-to-point")
    metric = ErrorMetric::PointToPoint;
  else if (name == "point-to-plane")
    metric = ErrorMetric::PointToPlane;
  else
    return false;
  return true;
}
} // namespace pcl_semantic
