#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/io/pcd_header_check.h>

#include <cctype>
#include <cstdint>
#include <algorithm>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

namespace pcl_semantic
{
namespace
{
constexpr std::size_t kMaxHeaderBytes = 1 << 16; // PCL's own headers take ~250 bytes
constexpr std::size_t kMaxFields = 1024;
constexpr std::uint64_t kMaxCount = 1 << 16;
constexpr std::uint64_t kMaxInt = 2147483647; // PCL keeps point counts and sizes in int
/// LZF turns at most 3 bytes into 264 (a back reference): no stream expands more than ~88×.
constexpr std::uint64_t kMaxLzfExpansion = 100;

/// PCL 1.13's PCDReader::readHeader recognises a line by the PREFIX of its first word, in this
/// order ("POINTSX" is a POINTS line to it). "" = not a header line (PCL stops reading there).
std::string
pclKeyOf(const std::string& word)
{
  static const char* const kKeys[] = {"VERSION", "FIELDS", "COLUMNS", "SIZE",      "TYPE",
                                      "COUNT",   "WIDTH",  "HEIGHT",  "VIEWPOINT", "POINTS", "DATA"};
  for (const char* key : kKeys)
    if (word.compare(0, std::strlen(key), key) == 0)
      return std::string(key) == "COLUMNS" ? "FIELDS" : key;
  return "";
}

bool
parseUnsigned(const std::string& s, std::uint64_t& value)
{
  if (s.empty() || s.size() > 12 || s.find_first_not_of("0123456789") != std::string::npos)
    return false;
  value = std::stoull(s);
  return true;
}
} // namespace

std::vector<std::string>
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
  std::string head(static_cast<std::size_t>(std::min<std::uint64_t>(file_size, kMaxHeaderBytes)), '\0');
  in.read(&head[0], static_cast<std::streamsize>(head.size()));
  if (!in)
    throw IoError(path + ": cannot be read");

  std::set<std::string> seen;
  std::size_t fields = 0;
  std::vector<std::string> field_names;
  std::vector<std::uint64_t> sizes, counts;
  std::uint64_t width = 0, height = 0, points = 0;
  std::string encoding;
  std::uint64_t body_start = 0;
  auto pointBytes = [&] {
    std::uint64_t bytes = 0;
    for (std::size_t i = 0; i < fields; ++i)
      bytes += sizes[i] * counts[i];
    return bytes;
  };

  // The lines PCL reads as header lines: up to the first line that is none, and (like PCL)
  // also the first one after DATA.
  for (std::size_t pos = 0;;) {
    const std::size_t end = head.find('\n', pos);
    // Before DATA a line must end in the first 64 KB; after it only its first word matters
    // (binary data may run on for megabytes without a newline byte).
    if (end == std::string::npos && head.size() < file_size && !seen.count("DATA"))
      fail("no DATA line in the first 64 KB");
    const std::size_t line_end = end == std::string::npos ? head.size() : end;
    std::istringstream line(head.substr(pos, line_end - pos));
    pos = line_end + 1;
    std::vector<std::string> t;
    for (std::string word; line >> word;)
      t.push_back(word);
    const bool at_end = end == std::string::npos;
    if (t.empty() || t[0][0] == '#') { // PCL skips empty lines and comments
      if (at_end)
        break;
      continue;
    }
    const std::string key = pclKeyOf(t[0]);
    if (seen.count("DATA")) {
      if (!key.empty()) // PCL would still parse it, e.g. a POINTS line that sizes its buffer
        fail("header line '" + t[0] + "' after DATA");
      break;
    }
    if (key.empty())
      fail("unknown header line '" + t[0].substr(0, 32) + "' before DATA");
    if (t[0] != key && !(key == "FIELDS" && t[0] == "COLUMNS"))
      fail("garbled header key '" + t[0].substr(0, 32) + "'");
    if (!seen.insert(key).second)
      fail("repeated " + key + " line");
    const std::size_t values = t.size() - 1;
    if (key == "FIELDS") {
      if (values == 0 || values > kMaxFields)
        fail("FIELDS must name 1.." + std::to_string(kMaxFields) + " fields");
      fields = values;
      field_names.assign(t.begin() + 1, t.end());
      sizes.assign(fields, 4); // PCL's defaults for files without SIZE / TYPE / COUNT
      counts.assign(fields, 1);
    }
    else if (key == "SIZE" || key == "TYPE" || key == "COUNT") {
      if (!seen.count("FIELDS") || values != fields)
        fail(key + " must follow FIELDS with one entry per field");
      if (key != "SIZE" && !seen.count("SIZE"))
        fail(key + " before SIZE");
      if (key == "COUNT" && !seen.count("TYPE"))
        fail("COUNT before TYPE");
      for (std::size_t i = 0; i < fields; ++i) {
        const std::string& v = t[i + 1];
        const std::string field = " of field " + std::to_string(i + 1);
        if (key == "SIZE") {
          if (!parseUnsigned(v, sizes[i]) || (sizes[i] != 1 && sizes[i] != 2 && sizes[i] != 4 && sizes[i] != 8))
            fail("SIZE" + field + " must be 1, 2, 4 or 8");
        }
        else if (key == "TYPE") {
          const char type = static_cast<char>(std::toupper(static_cast<unsigned char>(v[0])));
          if (v.size() != 1 || (type != 'I' && type != 'U' && type != 'F' && type != 'B'))
            fail("TYPE" + field + " must be I, U, F or B");
          if ((type == 'F' && sizes[i] != 4 && sizes[i] != 8) || (type == 'B' && sizes[i] != 1))
            fail("TYPE" + field + " does not fit its SIZE");
        }
        else if (!parseUnsigned(v, counts[i]) || counts[i] > kMaxCount)
          fail("COUNT" + field + " must be 0.." + std::to_string(kMaxCount));
      }
      if (seen.count("POINTS")) // PCL sized its buffer with the point size known at POINTS
        fail(key + " after POINTS");
    }
    else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      std::uint64_t v = 0;
      if (values != 1 || !parseUnsigned(t[1], v) || v > kMaxInt)
        fail(key + " must be one whole number up to " + std::to_string(kMaxInt));
      (key == "WIDTH" ? width : key == "HEIGHT" ? height : points) = v;
      // PCL allocates POINTS x point size right here, whatever the encoding.
      if (key == "POINTS" && v * pointBytes() > kMaxLzfExpansion * file_size + (1 << 20))
        fail("POINTS " + t[1] + " cannot fit in a file of " + std::to_string(file_size) + " bytes");
    }
    else if (key == "VIEWPOINT") {
      if (values < 7)
        fail("VIEWPOINT needs 7 values");
    }
    else if (key == "DATA") {
      if (values != 1 || (t[1] != "ascii" && t[1] != "binary" && t[1] != "binary_compressed"))
        fail("DATA must be ascii, binary or binary_compressed");
      encoding = t[1];
      body_start = pos;
    }
    if (at_end)
      break;
  }
  if (!seen.count("DATA"))
    fail("no header: no DATA line");
  if (!seen.count("FIELDS"))
    fail("no FIELDS line");
  if (!seen.count("POINTS"))
    fail("no POINTS line");
  // Without TYPE, PCL keeps its FIELDS default (FLOAT32) for every field and writes 4 bytes per
  // value whatever SIZE says: a smaller SIZE overruns its buffer (fuzz find), a larger one
  // misreads.
  if (seen.count("SIZE") && !seen.count("TYPE"))
    for (std::size_t i = 0; i < fields; ++i)
      if (sizes[i] != 4)
        fail("SIZE of field " + std::to_string(i + 1) + " is " + std::to_string(sizes[i]) +
             " but there is no TYPE line (PCL then reads 4-byte floats)");
  // PCL's defaults for older files: no WIDTH and HEIGHT = unorganized, no HEIGHT = 1 row.
  if (!seen.count("WIDTH") && !seen.count("HEIGHT")) {
    width = points;
    height = 1;
  }
  else if (!seen.count("HEIGHT"))
    height = 1;
  else if (!seen.count("WIDTH"))
    fail("HEIGHT without WIDTH");
  if (width * height != points)
    fail("WIDTH x HEIGHT = " + std::to_string(width) + " x " + std::to_string(height) +
         " is not POINTS = " + std::to_string(points));

  const std::uint64_t body = file_size > body_start ? file_size - body_start : 0;
  const std::uint64_t data_bytes = points * pointBytes(); // < 2^31 · 2^26: no overflow
  std::uint64_t values_per_point = 0;
  for (const auto c : counts)
    values_per_point += c;
  if (encoding == "ascii") {
    if (points * values_per_point > body)
      fail("POINTS " + std::to_string(points) + " need more data than the file holds");
  }
  else if (encoding == "binary") {
    if (data_bytes > body)
      fail("POINTS " + std::to_string(points) + " need " + std::to_string(data_bytes) +
           " data bytes, the file holds " + std::to_string(body));
  }
  else if (points > 0) {
    // binary_compressed: uint32 compressed size, uint32 uncompressed size, LZF stream.
    unsigned char sizes_le[8];
    in.clear();
    in.seekg(static_cast<std::streamoff>(body_start));
    if (body < 8 || !in.read(reinterpret_cast<char*>(sizes_le), 8))
      fail("no compressed block after DATA");
    auto le32 = [&sizes_le](int at) {
      return std::uint64_t(sizes_le[at]) | std::uint64_t(sizes_le[at + 1]) << 8 |
             std::uint64_t(sizes_le[at + 2]) << 16 | std::uint64_t(sizes_le[at + 3]) << 24;
    };
    const std::uint64_t compressed = le32(0), uncompressed = le32(4);
    if (compressed > body - 8)
      fail("the compressed block claims " + std::to_string(compressed) + " bytes, the file holds " +
           std::to_string(body - 8));
    if (uncompressed != data_bytes)
      fail("the compressed block unpacks to " + std::to_string(uncompressed) + " bytes, POINTS need " +
           std::to_string(data_bytes));
    if (uncompressed > kMaxLzfExpansion * compressed + 1024)
      fail("the compressed block cannot unpack to " + std::to_string(uncompressed) + " bytes");
  }
  return field_names;
}
} // namespace pcl_semantic
