#pragma once
/// \file pcd_field_reader.h
/// Reads one numeric field of a pcl::PCLPointCloud2, whatever its PCD type.

#include <pcl/PCLPointCloud2.h>

#include <cstddef>
#include <cstdint>
#include <string>

namespace pcl_semantic
{
/// One field of an untyped cloud, checked against the cloud's point step, read as double.
/// pcl::fromPCLPointCloud2 copies sizeof(member) bytes from a field of the same name whatever
/// its declared SIZE and TYPE; this reader converts every PCD type (I, U, F of 1, 2, 4, 8
/// bytes) and never reads outside the point.
class PcdFieldReader
{
public:
  PcdFieldReader() = default;

  /// The field `name` of `cloud` (first element if COUNT > 1). Throws InputError naming
  /// `source` if the field is missing, has COUNT 0 or an unknown type; IoError if it lies
  /// outside the cloud's point step.
  static PcdFieldReader
  find(const pcl::PCLPointCloud2& cloud, const std::string& name, const std::string& source);

  /// True if `cloud` has a field called `name`.
  static bool
  has(const pcl::PCLPointCloud2& cloud, const std::string& name);

  /// The value at `point` (start of one point's bytes, point_step long).
  double
  read(const std::uint8_t* point) const;

private:
  std::size_t offset_ = 0;
  std::uint8_t datatype_ = 0;
};
} // namespace pcl_semantic
