#include <pcl_semantic/io/ply_reader.h>
#include <pcl_semantic/common/errors.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <vector>

namespace fs = std::filesystem;

namespace pcl_semantic
{
namespace
{
enum class Encoding { Ascii, BinaryLittleEndian, BinaryBigEndian };

enum class ScalarKind { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

struct ScalarType
{
  ScalarKind kind = ScalarKind::Float32;
  std::size_t size = 4;
};

/// PLY's scalar type names, old (char ... double) and new (int8 ... float64) spellings.
bool
scalarTypeNamed(const std::string& name, ScalarType& type)
{
  static const std::pair<const char*, ScalarType> kTypes[] = {
      {"char", {ScalarKind::Int8, 1}},     {"int8", {ScalarKind::Int8, 1}},
      {"uchar", {ScalarKind::UInt8, 1}},   {"uint8", {ScalarKind::UInt8, 1}},
      {"short", {ScalarKind::Int16, 2}},   {"int16", {ScalarKind::Int16, 2}},
      {"ushort", {ScalarKind::UInt16, 2}}, {"uint16", {ScalarKind::UInt16, 2}},
      {"int", {ScalarKind::Int32, 4}},     {"int32", {ScalarKind::Int32, 4}},
      {"uint", {ScalarKind::UInt32, 4}},   {"uint32", {ScalarKind::UInt32, 4}},
      {"float", {ScalarKind::Float32, 4}}, {"float32", {ScalarKind::Float32, 4}},
      {"double", {ScalarKind::Float64, 8}}, {"float64", {ScalarKind::Float64, 8}}};
  for (const auto& [type_name, scalar] : kTypes)
    if (name == type_name) {
      type = scalar;
      return true;
    }
  return false;
}

struct Property
{
  std::string name;
  ScalarType type;            ///< of the value, or of a list's items
  bool is_list = false;
  ScalarType count_type;      ///< lists only
};

struct Element
{
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> properties;
};

struct Header
{
  Encoding encoding = Encoding::Ascii;
  std::vector<Element> elements;
  std::size_t data_offset = 0;  ///< first byte after the end_header line
};

std::vector<std::string>
tokensOf(const std::string& line)
{
  std::istringstream in(line);
  std::vector<std::string> tokens;
  for (std::string token; in >> token;)
    tokens.push_back(token);
  return tokens;
}

Header
parseHeader(const std::string& bytes, const std::string& path)
{
  auto corrupt = [&](const std::string& what) { return IoError(path + ": not a readable PLY file (" + what + ")"); };
  Header header;
  bool have_format = false, magic = false;
  std::size_t pos = 0;
  for (int line_no = 1;; ++line_no) {
    const std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos)
      throw corrupt(magic ? "no end_header line" : "no 'ply' line");
    std::string line = bytes.substr(pos, eol - pos);
    pos = eol + 1;
    if (!line.empty() && line.back() == '\r')
      line.pop_back();
    if (!magic) {
      if (line != "ply")
        throw corrupt("does not start with a 'ply' line");
      magic = true;
      continue;
    }
    const std::vector<std::string> t = tokensOf(line);
    const std::string where = "header line " + std::to_string(line_no);
    if (t.empty() || t[0] == "comment" || t[0] == "obj_info")
      continue;
    if (t[0] == "end_header") {
      if (!have_format)
        throw corrupt("no format line");
      header.data_offset = pos;
      return header;
    }
    if (t[0] == "format") {
      if (t.size() != 3 || t[2] != "1.0")
        throw corrupt(where + ": expected 'format ascii|binary_little_endian|binary_big_endian 1.0'");
      if (t[1] == "ascii")
        header.encoding = Encoding::Ascii;
      else if (t[1] == "binary_little_endian")
        header.encoding = Encoding::BinaryLittleEndian;
      else if (t[1] == "binary_big_endian")
        header.encoding = Encoding::BinaryBigEndian;
      else
        throw corrupt(where + ": unknown format '" + t[1] + "'");
      have_format = true;
    } else if (t[0] == "element") {
      Element element;
      if (t.size() != 3)
        throw corrupt(where + ": expected 'element NAME COUNT'");
      element.name = t[1];
      const auto [end, ec] = std::from_chars(t[2].data(), t[2].data() + t[2].size(), element.count);
      if (ec != std::errc() || end != t[2].data() + t[2].size())
        throw corrupt(where + ": element count '" + t[2] + "' is not a whole number");
      header.elements.push_back(element);
    } else if (t[0] == "property") {
      if (header.elements.empty())
        throw corrupt(where + ": property before any element");
      Property property;
      const bool list = t.size() == 5 && t[1] == "list";
      if (list) {
        property.is_list = true;
        property.name = t[4];
        if (!scalarTypeNamed(t[2], property.count_type) || !scalarTypeNamed(t[3], property.type))
          throw corrupt(where + ": unknown list type '" + t[2] + "' or '" + t[3] + "'");
        if (property.count_type.kind == ScalarKind::Float32 || property.count_type.kind == ScalarKind::Float64)
          throw corrupt(where + ": a list count must be an integer type");
      } else {
        if (t.size() != 3)
          throw corrupt(where + ": expected 'property TYPE NAME' or 'property list COUNT_TYPE TYPE NAME'");
        property.name = t[2];
        if (!scalarTypeNamed(t[1], property.type))
          throw corrupt(where + ": unknown property type '" + t[1] + "'");
      }
      header.elements.back().properties.push_back(property);
    } else {
      throw corrupt(where + ": unknown keyword '" + t[0] + "'");
    }
  }
}

/// Reads the data section value by value, in either encoding. Every read says whether the
/// data held one more value; the caller turns "no" into a truncation error.
class DataCursor
{
public:
  DataCursor(const std::string& bytes, std::size_t offset, Encoding encoding)
    : at_(bytes.data() + offset), end_(bytes.data() + bytes.size()), encoding_(encoding)
  {
    const std::uint16_t probe = 1;
    const bool host_little = *reinterpret_cast<const std::uint8_t*>(&probe) == 1;
    swap_ = encoding == Encoding::BinaryLittleEndian ? !host_little : host_little;
  }

  std::size_t
  remaining() const { return static_cast<std::size_t>(end_ - at_); }
  bool
  ascii() const { return encoding_ == Encoding::Ascii; }

  /// One value of type `type`; false if the data ends first. `token` receives the ASCII text
  /// (for the error message) when it is not a number: then `bad_number` is set.
  bool
  read(const ScalarType& type, double& value, bool& bad_number, std::string& token)
  {
    bad_number = false;
    return ascii() ? readAscii(value, bad_number, token) : readBinary(type, value);
  }

  /// Skips `count` binary values of `size` bytes each; false if the data ends first.
  bool
  skipBinary(std::uint64_t count, std::size_t size)
  {
    if (size != 0 && count > remaining() / size)
      return false;
    at_ += count * size;
    return true;
  }

private:
  bool
  readBinary(const ScalarType& type, double& value)
  {
    if (remaining() < type.size)
      return false;
    unsigned char raw[8];
    std::memcpy(raw, at_, type.size);
    at_ += type.size;
    if (swap_)
      std::reverse(raw, raw + type.size);
    switch (type.kind) {
    case ScalarKind::Int8: value = decode<std::int8_t>(raw); break;
    case ScalarKind::UInt8: value = decode<std::uint8_t>(raw); break;
    case ScalarKind::Int16: value = decode<std::int16_t>(raw); break;
    case ScalarKind::UInt16: value = decode<std::uint16_t>(raw); break;
    case ScalarKind::Int32: value = decode<std::int32_t>(raw); break;
    case ScalarKind::UInt32: value = decode<std::uint32_t>(raw); break;
    case ScalarKind::Float32: value = decode<float>(raw); break;
    case ScalarKind::Float64: value = decode<double>(raw); break;
    }
    return true;
  }

  template <typename T>
  static double
  decode(const unsigned char* raw)
  {
    T v;
    std::memcpy(&v, raw, sizeof(T));
    return static_cast<double>(v);
  }

  static bool
  isSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

  bool
  readAscii(double& value, bool& bad_number, std::string& token)
  {
    while (at_ < end_ && isSpace(*at_))
      ++at_;
    if (at_ == end_)
      return false;
    const char* begin = at_;
    while (at_ < end_ && !isSpace(*at_))
      ++at_;
    const char* number = begin + (*begin == '+' ? 1 : 0);  // from_chars refuses a leading '+'
    const auto [end, ec] = std::from_chars(number, at_, value);
    if (ec != std::errc() || end != at_) {
      bad_number = true;
      token.assign(begin, std::min<std::size_t>(at_ - begin, 40));
    }
    return true;
  }

  const char* at_;
  const char* end_;
  Encoding encoding_;
  bool swap_ = false;
};

std::string
readWholeFile(const std::string& path)
{
  std::error_code ec;
  if (!fs::exists(path, ec))
    throw IoError(path + ": no such file");
  if (fs::is_directory(path, ec))
    throw IoError(path + ": is a directory, expected a .ply file");
  if (!fs::is_regular_file(path, ec))
    throw IoError(path + ": not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw IoError(path + ": cannot open");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad())
    throw IoError(path + ": read error");
  return buffer.str();
}
/// The property index of x, y and z among the vertex's properties (the first of each name).
/// InputError for a missing one or one that is a list.
std::array<int, 3>
coordinateProperties(const Element& vertex, const std::string& path)
{
  std::array<int, 3> axis_of_property = {-1, -1, -1};
  for (std::size_t k = 0; k < vertex.properties.size(); ++k) {
    const Property& property = vertex.properties[k];
    for (int axis = 0; axis < 3; ++axis)
      if (property.name == std::string(1, char('x' + axis))) {
        if (property.is_list)
          throw InputError(path + ": vertex property '" + property.name + "' is a list, expected a number");
        if (axis_of_property[axis] < 0)
          axis_of_property[axis] = static_cast<int>(k);
      }
  }
  for (int axis = 0; axis < 3; ++axis)
    if (axis_of_property[axis] < 0)
      throw InputError(path + ": vertices have no '" + std::string(1, char('x' + axis)) + "' property");
  return axis_of_property;
}

/// Reads one instance of `element`, handing each scalar value to `use(property, value)` (list
/// items are read past). Throws naming the element and instance on a truncated file or a
/// non-number.
template <typename Use>
void
readInstance(DataCursor& data, const Element& element, std::uint64_t instance, const std::string& path, Use&& use)
{
  auto fail = [&](const std::string& what) {
    return IoError(path + ": " + what + " in element '" + element.name + "' " + std::to_string(instance) + " of " +
                   std::to_string(element.count));
  };
  auto next = [&](const ScalarType& type) {
    double value = 0.0;
    bool bad_number = false;
    std::string token;
    if (!data.read(type, value, bad_number, token))
      throw fail("data ends early (truncated file)");
    if (bad_number)
      throw fail("'" + token + "' is not a number");
    return value;
  };
  for (std::size_t k = 0; k < element.properties.size(); ++k) {
    const Property& property = element.properties[k];
    if (!property.is_list) {
      use(k, next(property.type));
      continue;
    }
    const double items = next(property.count_type);
    if (!(items >= 0) || items != std::floor(items))
      throw fail("list length " + std::to_string(items) + " is not a whole number >= 0");
    if (!data.ascii()) {
      if (!data.skipBinary(static_cast<std::uint64_t>(items), property.type.size))
        throw fail("data ends early (truncated file)");
    } else {
      if (items > double(data.remaining()))
        throw fail("data ends early (truncated file)");
      for (std::uint64_t i = 0; i < static_cast<std::uint64_t>(items); ++i)
        next(property.type);
    }
  }
}

/// No allocation by a count the file cannot hold: a vertex needs at least one byte per binary
/// value, or a character and a separator per ASCII value. IoError for a truncated file,
/// InputError for more vertices than a PCL cloud holds.
void
checkVertexCount(const Element& vertex, const DataCursor& data, const std::string& path)
{
  std::uint64_t min_bytes_per_vertex = 0;
  for (const Property& property : vertex.properties)
    min_bytes_per_vertex += data.ascii() ? 2 : (property.is_list ? property.count_type.size : property.type.size);
  const std::uint64_t count = vertex.count;
  if (count > (data.remaining() + 1) / min_bytes_per_vertex)
    throw IoError(path + ": header promises " + std::to_string(count) + " vertices, the file holds at most " +
                  std::to_string((data.remaining() + 1) / min_bytes_per_vertex) + " (truncated file)");
  if (count > std::numeric_limits<std::uint32_t>::max())
    throw InputError(path + ": " + std::to_string(count) + " vertices, more than a PCL cloud holds");
}
} // namespace

pcl::PointCloud<pcl::PointXYZ>::Ptr
readPlyVertices(const std::string& path)
{
  const std::string bytes = readWholeFile(path);
  if (bytes.empty())
    throw IoError(path + ": empty file, not a PLY file");
  const Header header = parseHeader(bytes, path);

  const auto vertex_element = std::find_if(header.elements.begin(), header.elements.end(),
                                           [](const Element& e) { return e.name == "vertex"; });
  if (vertex_element == header.elements.end())
    throw InputError(path + ": no 'vertex' element, so no points");
  const std::array<int, 3> axis_of_property = coordinateProperties(*vertex_element, path);
  if (vertex_element->count == 0)
    throw InputError(path + ": holds no points (0 vertices)");

  DataCursor data(bytes, header.data_offset, header.encoding);
  // Elements before the vertices (rare, allowed) are read past.
  for (auto element = header.elements.begin(); element != vertex_element; ++element) {
    if (element->properties.empty())
      continue;  // nothing stored, whatever the count
    for (std::uint64_t i = 0; i < element->count; ++i)
      readInstance(data, *element, i, path, [](std::size_t, double) {});
  }
  checkVertexCount(*vertex_element, data, path);

  const std::uint64_t count = vertex_element->count;
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->resize(static_cast<std::size_t>(count));
  bool dense = true;
  for (std::uint64_t i = 0; i < count; ++i) {
    pcl::PointXYZ& p = (*cloud)[i];
    readInstance(data, *vertex_element, i, path, [&](std::size_t property, double v) {
      if (int(property) == axis_of_property[0])
        p.x = static_cast<float>(v);
      else if (int(property) == axis_of_property[1])
        p.y = static_cast<float>(v);
      else if (int(property) == axis_of_property[2])
        p.z = static_cast<float>(v);
    });
    dense = dense && std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
  }
  cloud->width = static_cast<std::uint32_t>(count);
  cloud->height = 1;
  cloud->is_dense = dense;
  return cloud;
}
} // namespace pcl_semantic
