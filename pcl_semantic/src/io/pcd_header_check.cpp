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

/// What the header said so far, and where the body starts.
struct PcdHeader
{
  std::string path;
  std::uint64_t file_size = 0;
  std::set<std::string> seen;            ///< the keys read
  std::vector<std::string> field_names;
  std::vector<std::uint64_t> sizes, counts;
  std::uint64_t width = 0, height = 0, points = 0;
  std::string encoding;
  std::uint64_t body_start = 0;

  [[noreturn]] void
  fail(const std::string& why) const
  {
    throw IoError(path + ": not a readable .pcd file (" + why + ")");
  }
  bool has(const std::string& key) const { return seen.count(key) > 0; }
  std::size_t fields() const { return field_names.size(); }
  std::uint64_t
  pointBytes() const
  {
    std::uint64_t bytes = 0;
    for (std::size_t i = 0; i < fields(); ++i)
      bytes += sizes[i] * counts[i];
    return bytes;
  }
};

/// The file's first 64 KB (all of it if shorter); sets file_size.
std::string
readHead(std::ifstream& in, PcdHeader& h)
{
  in.seekg(0, std::ios::end);
  h.file_size = static_cast<std::uint64_t>(in.tellg());
  in.seekg(0);
  std::string head(static_cast<std::size_t>(std::min<std::uint64_t>(h.file_size, kMaxHeaderBytes)), '\0');
  in.read(&head[0], static_cast<std::streamsize>(head.size()));
  if (!in)
    throw IoError(h.path + ": cannot be read");
  return head;
}

/// One entry of a SIZE, TYPE or COUNT line (field i, 0-based).
void
parseFieldEntry(PcdHeader& h, const std::string& key, std::size_t i, const std::string& v)
{
  const std::string field = " of field " + std::to_string(i + 1);
  if (key == "SIZE") {
    if (!parseUnsigned(v, h.sizes[i]) || (h.sizes[i] != 1 && h.sizes[i] != 2 && h.sizes[i] != 4 && h.sizes[i] != 8))
      h.fail("SIZE" + field + " must be 1, 2, 4 or 8");
  }
  else if (key == "TYPE") {
    const char type = static_cast<char>(std::toupper(static_cast<unsigned char>(v[0])));
    if (v.size() != 1 || (type != 'I' && type != 'U' && type != 'F' && type != 'B'))
      h.fail("TYPE" + field + " must be I, U, F or B");
    if ((type == 'F' && h.sizes[i] != 4 && h.sizes[i] != 8) || (type == 'B' && h.sizes[i] != 1))
      h.fail("TYPE" + field + " does not fit its SIZE");
  }
  else if (!parseUnsigned(v, h.counts[i]) || h.counts[i] > kMaxCount)
    h.fail("COUNT" + field + " must be 0.." + std::to_string(kMaxCount));
}

/// A SIZE, TYPE or COUNT line: one entry per field, in PCL's order, before POINTS.
void
parseFieldTable(PcdHeader& h, const std::string& key, const std::vector<std::string>& t)
{
  if (!h.has("FIELDS") || t.size() - 1 != h.fields())
    h.fail(key + " must follow FIELDS with one entry per field");
  if (key != "SIZE" && !h.has("SIZE"))
    h.fail(key + " before SIZE");
  if (key == "COUNT" && !h.has("TYPE"))
    h.fail("COUNT before TYPE");
  for (std::size_t i = 0; i < h.fields(); ++i)
    parseFieldEntry(h, key, i, t[i + 1]);
  if (h.has("POINTS")) // PCL sized its buffer with the point size known at POINTS
    h.fail(key + " after POINTS");
}

/// One header line before DATA, its words `t` (t[0] is PCL's `key` for it); `next` is where
/// the following line starts (the body, after DATA).
void
parseHeaderLine(PcdHeader& h, const std::string& key, const std::vector<std::string>& t, std::size_t next)
{
  const std::size_t values = t.size() - 1;
  if (key == "FIELDS") {
    if (values == 0 || values > kMaxFields)
      h.fail("FIELDS must name 1.." + std::to_string(kMaxFields) + " fields");
    h.field_names.assign(t.begin() + 1, t.end());
    h.sizes.assign(values, 4); // PCL's defaults for files without SIZE / TYPE / COUNT
    h.counts.assign(values, 1);
  }
  else if (key == "SIZE" || key == "TYPE" || key == "COUNT")
    parseFieldTable(h, key, t);
  else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
    std::uint64_t v = 0;
    if (values != 1 || !parseUnsigned(t[1], v) || v > kMaxInt)
      h.fail(key + " must be one whole number up to " + std::to_string(kMaxInt));
    (key == "WIDTH" ? h.width : key == "HEIGHT" ? h.height : h.points) = v;
    // PCL allocates POINTS x point size right here, whatever the encoding.
    if (key == "POINTS" && v * h.pointBytes() > kMaxLzfExpansion * h.file_size + (1 << 20))
      h.fail("POINTS " + t[1] + " cannot fit in a file of " + std::to_string(h.file_size) + " bytes");
  }
  else if (key == "VIEWPOINT") {
    if (values < 7)
      h.fail("VIEWPOINT needs 7 values");
  }
  else if (key == "DATA") {
    if (values != 1 || (t[1] != "ascii" && t[1] != "binary" && t[1] != "binary_compressed"))
      h.fail("DATA must be ascii, binary or binary_compressed");
    h.encoding = t[1];
    h.body_start = next;
  }
}

/// The lines PCL reads as header lines: up to the first line that is none, and (like PCL)
/// also the first one after DATA.
void
parseHeaderLines(PcdHeader& h, const std::string& head)
{
  for (std::size_t pos = 0;;) {
    const std::size_t end = head.find('\n', pos);
    // Before DATA a line must end in the first 64 KB; after it only its first word matters
    // (binary data may run on for megabytes without a newline byte).
    if (end == std::string::npos && head.size() < h.file_size && !h.has("DATA"))
      h.fail("no DATA line in the first 64 KB");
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
    if (h.has("DATA")) {
      if (!key.empty()) // PCL would still parse it, e.g. a POINTS line that sizes its buffer
        h.fail("header line '" + t[0] + "' after DATA");
      break;
    }
    if (key.empty())
      h.fail("unknown header line '" + t[0].substr(0, 32) + "' before DATA");
    if (t[0] != key && !(key == "FIELDS" && t[0] == "COLUMNS"))
      h.fail("garbled header key '" + t[0].substr(0, 32) + "'");
    if (!h.seen.insert(key).second)
      h.fail("repeated " + key + " line");
    parseHeaderLine(h, key, t, pos);
    if (at_end)
      break;
  }
}

/// The keys that must be there and agree: DATA, FIELDS, POINTS; SIZE only with TYPE; WIDTH x
/// HEIGHT = POINTS (with PCL's defaults for older files).
void
checkHeaderComplete(PcdHeader& h)
{
  if (!h.has("DATA"))
    h.fail("no header: no DATA line");
  if (!h.has("FIELDS"))
    h.fail("no FIELDS line");
  if (!h.has("POINTS"))
    h.fail("no POINTS line");
  // Without TYPE, PCL keeps its FIELDS default (FLOAT32) for every field and writes 4 bytes per
  // value whatever SIZE says: a smaller SIZE overruns its buffer (fuzz find), a larger one
  // misreads.
  if (h.has("SIZE") && !h.has("TYPE"))
    for (std::size_t i = 0; i < h.fields(); ++i)
      if (h.sizes[i] != 4)
        h.fail("SIZE of field " + std::to_string(i + 1) + " is " + std::to_string(h.sizes[i]) +
               " but there is no TYPE line (PCL then reads 4-byte floats)");
  // PCL's defaults for older files: no WIDTH and HEIGHT = unorganized, no HEIGHT = 1 row.
  if (!h.has("WIDTH") && !h.has("HEIGHT")) {
    h.width = h.points;
    h.height = 1;
  }
  else if (!h.has("HEIGHT"))
    h.height = 1;
  else if (!h.has("WIDTH"))
    h.fail("HEIGHT without WIDTH");
  if (h.width * h.height != h.points)
    h.fail("WIDTH x HEIGHT = " + std::to_string(h.width) + " x " + std::to_string(h.height) +
           " is not POINTS = " + std::to_string(h.points));
}

/// binary_compressed: uint32 compressed size, uint32 uncompressed size, then the LZF stream,
/// which must fit the file and unpack to the points' bytes.
void
checkCompressedBlock(std::ifstream& in, const PcdHeader& h, std::uint64_t body, std::uint64_t data_bytes)
{
  unsigned char sizes_le[8];
  in.clear();
  in.seekg(static_cast<std::streamoff>(h.body_start));
  if (body < 8 || !in.read(reinterpret_cast<char*>(sizes_le), 8))
    h.fail("no compressed block after DATA");
  auto le32 = [&sizes_le](int at) {
    return std::uint64_t(sizes_le[at]) | std::uint64_t(sizes_le[at + 1]) << 8 |
           std::uint64_t(sizes_le[at + 2]) << 16 | std::uint64_t(sizes_le[at + 3]) << 24;
  };
  const std::uint64_t compressed = le32(0), uncompressed = le32(4);
  if (compressed > body - 8)
    h.fail("the compressed block claims " + std::to_string(compressed) + " bytes, the file holds " +
           std::to_string(body - 8));
  if (uncompressed != data_bytes)
    h.fail("the compressed block unpacks to " + std::to_string(uncompressed) + " bytes, POINTS need " +
           std::to_string(data_bytes));
  if (uncompressed > kMaxLzfExpansion * compressed + 1024)
    h.fail("the compressed block cannot unpack to " + std::to_string(uncompressed) + " bytes");
}

/// The body after DATA can hold the points: a byte per value (ascii), the points' bytes
/// (binary), or a compressed block that unpacks to them.
void
checkBodySize(std::ifstream& in, const PcdHeader& h)
{
  const std::uint64_t body = h.file_size > h.body_start ? h.file_size - h.body_start : 0;
  const std::uint64_t data_bytes = h.points * h.pointBytes(); // < 2^31 · 2^26: no overflow
  std::uint64_t values_per_point = 0;
  for (const auto c : h.counts)
    values_per_point += c;
  if (h.encoding == "ascii") {
    if (h.points * values_per_point > body)
      h.fail("POINTS " + std::to_string(h.points) + " need more data than the file holds");
  }
  else if (h.encoding == "binary") {
    if (data_bytes > body)
      h.fail("POINTS " + std::to_string(h.points) + " need " + std::to_string(data_bytes) +
             " data bytes, the file holds " + std::to_string(body));
  }
  else if (h.points > 0)
    checkCompressedBlock(in, h, body, data_bytes);
}
} // namespace

std::vector<std::string>
checkPcdHeader(const std::string& path)
{
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw IoError(path + ": cannot be opened");
  PcdHeader header;
  header.path = path;
  const std::string head = readHead(in, header);
  parseHeaderLines(header, head);
  checkHeaderComplete(header);
  checkBodySize(in, header);
  return header.field_names;
}
} // namespace pcl_semantic
