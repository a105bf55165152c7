#pragma once
/// \file takes_part.h
/// The one rule for which points take part in search and pairing: finite, and not an
/// artefact (robot body, scanner mount) unless artefacts are matched.

#include <pcl_semantic/common/point_types.h>

#include <cmath>
#include <cstdint>
#include <vector>

namespace pcl_semantic
{
/// x, y and z finite (PCL marks a missing return with NaN).
template <typename PointT>
inline bool
isFinitePoint(const PointT& p)
{
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

/// A point of label `label` takes part: finite, and not on the robot unless `match_artefacts`
/// (the label is passed apart: PCL's ICP drops the labels of its moved copy).
template <typename PointT>
inline bool
takesPart(const PointT& p, std::uint32_t label, bool match_artefacts)
{
  return isFinitePoint(p) && (match_artefacts || label != static_cast<std::uint32_t>(SemanticLabel::Artefact));
}

/// The labels a KdTreeForest leaves out under the same rule (its finite test is its own).
inline std::vector<std::uint32_t>
excludedLabels(bool match_artefacts)
{
  if (match_artefacts)
    return {};
  return {static_cast<std::uint32_t>(SemanticLabel::Artefact)};
}
} // namespace pcl_semantic
