#include <pcl_semantic/common/point_types.h>

namespace pcl_semantic
{
const char*
labelName(std::uint32_t label)
{
  switch (label) {
  case 0: return "unknown";
  case 1: return "floor";
  case 2: return "object";
  case 3: return "ceiling";
  case 4: return "artefact";
  default: return "invalid";
  }
}

LabelColor
labelColor(std::uint32_t label)
{
  switch (label) {
  case 1: return {0, 0, 255};     // floor: blue
  case 2: return {255, 255, 0};   // object: yellow
  case 3: return {255, 0, 0};     // ceiling: red
  case 4: return {0, 255, 0};     // artefact: green
  default: return {128, 128, 128}; // unknown: grey
  }
}
} // namespace pcl_semantic
