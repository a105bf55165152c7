#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/io/pcd_field_reader.h>

#include <pcl/PCLPointField.h>
#include <pcl/common/io.h>

#include <cstring>
#include <limits>

namespace pcl_semantic
{
namespace
{
template <typename T>
double
readAs(const std::uint8_t* at)
{
  T value;
  std::memcpy(&value, at, sizeof(T)); // fields need not be aligned
  return static_cast<double>(value);
}
} // namespace

bool
PcdFieldReader::has(const pcl::PCLPointCloud2& cloud, const std::string& name)
{
  for (const auto& field : cloud.fields)
    if (field.name == name)
      return true;
  return false;
}

PcdFieldReader
PcdFieldReader::find(const pcl::PCLPointCloud2& cloud, const std::string& name, const std::string& source)
{
  for (const auto& field : cloud.fields) {
    if (field.name != name)
      continue;
    const std::size_t size = pcl::getFieldSize(field.datatype);
    if (size == 0)
      throw InputError(source + ": field '" + name + "' has a type PCD does not define");
    if (field.count == 0)
      throw InputError(source + ": field '" + name + "' has COUNT 0");
    if (std::size_t(field.offset) + size > cloud.point_step)
      throw IoError(source + ": field '" + name + "' lies outside the point (corrupt header)");
    PcdFieldReader reader;
    reader.offset_ = field.offset;
    reader.datatype_ = field.datatype;
    return reader;
  }
  throw InputError(source + ": has no '" + name + "' field");
}

double
PcdFieldReader::read(const std::uint8_t* point) const
{
  const std::uint8_t* at = point + offset_;
  switch (datatype_) {
  case pcl::PCLPointField::INT8: return readAs<std::int8_t>(at);
  case pcl::PCLPointField::UINT8: return readAs<std::uint8_t>(at);
  case pcl::PCLPointField::INT16: return readAs<std::int16_t>(at);
  case pcl::PCLPointField::UINT16: return readAs<std::uint16_t>(at);
  case pcl::PCLPointField::INT32: return readAs<std::int32_t>(at);
  case pcl::PCLPointField::UINT32: return readAs<std::uint32_t>(at);
  case pcl::PCLPointField::FLOAT32: return readAs<float>(at);
  case pcl::PCLPointField::FLOAT64: return readAs<double>(at);
  case pcl::PCLPointField::INT64: return readAs<std::int64_t>(at);
  case pcl::PCLPointField::UINT64: return readAs<std::uint64_t>(at);
  case pcl::PCLPointField::BOOL: return *at != 0 ? 1.0 : 0.0; // not as bool: any byte may be there
  default: return std::numeric_limits<double>::quiet_NaN(); // find() admits no other type
  }
}
} // namespace pcl_semantic
