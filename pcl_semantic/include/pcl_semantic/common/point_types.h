#pragma once
/// \file point_types.h
/// The labelled point type of pcl_semantic, the label values and their viewing colours.

#include <cstdint>
#include <string>
#include <type_traits>

#include <pcl/point_types.h>
#include <pcl/register_point_struct.h>
#include <pcl/type_traits.h>

namespace pcl_semantic
{
/// Semantic classes of the paper (section 2) plus "artefact" for hits on the robot itself.
/// The numeric values are stored in the `label` field of .pcd files: keep them stable.
enum class SemanticLabel : std::uint32_t
{
  Unknown = 0,   ///< no return, or no gradient could be computed
  Floor = 1,     ///< surface facing up (drivable)
  Object = 2,    ///< walls and everything else
  Ceiling = 3,   ///< surface facing down
  Artefact = 4   ///< robot body / scanner mount self-hits
};

/// Number of label values (for per-label arrays indexed by label).
constexpr std::size_t kNumLabels = 5;

/// True for the values of SemanticLabel.
inline constexpr bool
isValidLabel(std::uint32_t label) { return label < kNumLabels; }

/// Lower-case name of a label ("floor", "object", ...), "invalid" for other values.
const char*
labelName(std::uint32_t label);

/// Paper colours (Fig. 3): floor blue, object yellow, ceiling red, artefact green, unknown grey.
struct LabelColor { std::uint8_t r, g, b; };
LabelColor
labelColor(std::uint32_t label);

/// A 3D point with a colour and a semantic label.  Memory layout and fields match
/// pcl::PointXYZRGBL, so it works with every templated PCL algorithm and .pcd I/O;
/// it is a type of its own so code can tell "labelled by pcl_semantic" apart.
struct EIGEN_ALIGN16 PointXYZSemantic
{
  PCL_ADD_POINT4D;
  PCL_ADD_RGB;
  std::uint32_t label;

  inline PointXYZSemantic() : PointXYZSemantic(0.f, 0.f, 0.f) {}
  inline PointXYZSemantic(float _x, float _y, float _z, std::uint32_t _label = 0)
  {
    x = _x; y = _y; z = _z; data[3] = 1.0f;
    label = _label;
    const LabelColor c = labelColor(_label);
    r = c.r; g = c.g; b = c.b; a = 255;
  }
  PCL_MAKE_ALIGNED_OPERATOR_NEW
};

/// Sets the label of any labelled PCL point and, where the type has a colour, the matching
/// paper colour, so `pcl_viewer out.pcd` shows the classes as in the paper.
template <typename PointT>
inline void
setSemanticLabel(PointT& p, SemanticLabel label)
{
  p.label = static_cast<std::uint32_t>(label);
  if constexpr (pcl::traits::has_color_v<PointT>) {
    const LabelColor c = labelColor(p.label);
    p.r = c.r; p.g = c.g; p.b = c.b; p.a = 255;
  }
}

template <typename PointT>
inline SemanticLabel
getSemanticLabel(const PointT& p) { return static_cast<SemanticLabel>(p.label); }

} // namespace pcl_semantic

POINT_CLOUD_REGISTER_POINT_STRUCT(pcl_semantic::PointXYZSemantic,
                                  (float, x, x)
                                  (float, y, y)
                                  (float, z, z)
                                  (float, rgb, rgb)
                                  (std::uint32_t, label, label))
