#include <pcl_semantic/errors.h>
#include <pcl_semantic/pcd_header_check.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

namespace pcl_semantic
{
namespace
{
constexpr std::size_t kMaxHeaderBytes = 1 << 16; // PCL's own files need ~250
constexpr std::size_t kMaxFields = 1024;
constexpr std::uint64_t kMaxCount = 1 << 20;
/// LZF turns at most 3 bytes into 264 (a back reference): no stream expands more than ~88×.
constexpr std::uint64_t kMaxLzfExpansion = 100;

std::vector<std::string>
tokens(const std::string& line)
{
  std::istringstream in(line);
  std::vector<std::string> out;
  for (std::string t; in >> t;)
    out.push_back(t);
  return out;
}

bool
parseUnsigned(const std::string& s, std::uint64_t& value)
{
  if (s.empty() || s.size() > 19 || s.find_first_not_of("0123456789") != std::string::npos)
    return false;
  value = std::stoull(s);
  return true;
}
} // namespace

void
checkPcdHeader(const std::string& path)
{
  auto fail = [&path](const std::string& why) {
    throw IoError(path + ": not a readable .pcd file (" + why + ")");
  };
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw IoError(path + ": cannot be opened");
  in.seekg(0, std::ios::end);
  const std::uint64_t file_size = static_cast<std::uint64_t>(in.tellg());
  in.seekg(0);

  std::map<std::string, std::vector<std::string>> header;
  std::string line;
  std::size_t read = 0;
  bool data_seen = false;
  while (!data_seen && std::getline(in, line)) {
    read += line.size() + 1;
    if (read > kMaxHeaderBytes)
      fail("no DATA line in the first 64 KB");
    if (line.empty() || line[0] == '#')
      continue;
    std::vector<std::string> t = tokens(line);
    if (t.empty())
      continue;
    const std::string key = t.front();
    t.erase(t.begin());
    if (header.count(key))
      fail("repeated " + key + " line");
    data_seen = key == "DATA";
    header[key] = t;
  }
  if (!data_seen)
    fail("no header: no DATA line");
  for (const char* key : {"FIELDS", "SIZE", "TYPE", "WIDTH", "HEIGHT", "POINTS"})
    if (!header.count(key))
      fail(std::string("no ") + key + " line");

  const auto& fields = header["FIELDS"];
  if (fields.empty() || fields.size() > kMaxFields)
    fail("FIELDS must name 1.." + std::to_string(kMaxFields) + " fields");
  const auto& sizes = header["SIZE"];
  const auto& types = header["TYPE"];
  const std::vector<std::string> counts =
      header.count("COUNT") ? header["COUNT"] : std::vector<std::string>(fields.size(), "1");
  if (sizes.size() != fields.size() || types.size() != fields.size() || counts.size() != fields.size())
    fail("FIELDS, SIZE, TYPE and COUNT have different lengths");
  std::uint64_t point_bytes = 0, values_per_point = 0;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    std::uint64_t size = 0, count = 0;
    if (!parseUnsigned(sizes[i], size) || (size != 1 && size != 2 && size != 4 && size != 8))
      fail("SIZE of field " + std::to_string(i + 1) + " must be 1, 2, 4 or 8");
    const std::string& type = types[i];
    if (type != "I" && type != "U" && type != "F")
      fail("TYPE of field " + std::to_string(i + 1) + " must be I, U or F");
    if (type == "F" && size != 4 && size != 8)
      fail("field " + std::to_string(i + 1) + ": TYPE F needs SIZE 4 or 8");
    if (!parseUnsigned(counts[i], count) || count == 0 || count > kMaxCount)
      fail("COUNT of field " + std::to_string(i + 1) + " must be 1.." + std::to_string(kMaxCount));
    point_bytes += size * count;
    values_per_point += count;
  }

  std::uint64_t width = 0, height = 0, points = 0;
  if (header["WIDTH"].size() != 1 || !parseUnsigned(header["WIDTH"][0], width) ||
      header["HEIGHT"].size() != 1 || !parseUnsigned(header["HEIGHT"][0], height) ||
      header["POINTS"].size() != 1 || !parseUnsigned(header["POINTS"][0], points))
    fail("WIDTH, HEIGHT and POINTS must be one whole number each");
  if (width > UINT32_MAX || height > UINT32_MAX || width * height != points)
    fail("WIDTH x HEIGHT = " + std::to_string(width) + " x " + std::to_string(height) +
         " is not POINTS = " + std::to_string(points));

  const auto& data = header["DATA"];
  if (data.size() != 1)
    fail("DATA must be ascii, binary or binary_compressed");
  const std::uint64_t body = file_size > read ? file_size - read : 0;
  // points <= 2^32 and point_bytes <= 2^30: the product cannot overflow 64 bits.
  const std::uint64_t data_bytes = points * point_bytes;
  if (data[0] == "ascii") {
    if (points * values_per_point > body)
      fail("the header promises " + std::to_string(points) + " points, the file is too short for them");
  }
  else if (data[0] == "binary") {
    if (data_bytes > body)
      fail("the header promises " + std::to_string(data_bytes) + " data bytes, the file holds " +
           std::to_string(body));
  }
  else if (data[0] == "binary_compressed") {
    if (body < 8 || data_bytes > kMaxLzfExpansion * body + 1024 || data_bytes > UINT32_MAX)
      fail("the header promises more points than the compressed data can hold");
  }
  else
    fail("DATA must be ascii, binary or binary_compressed, not '" + data[0] + "'");
}
} // namespace pcl_semantic
