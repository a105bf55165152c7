// readPlyVertices: ASCII and binary PLY (both byte orders, every scalar type), elements before
// and after the vertices, and bad files (corrupt, truncated, missing x/y/z, empty).
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/io/ply_reader.h>

#include "test_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>

using namespace pcl_semantic;

namespace
{
struct TempDir : test_support::TempDir
{
  TempDir() : test_support::TempDir("ply_reader") {}
  std::string
  write(const std::string& name, const std::string& bytes) const
  {
    std::ofstream(path / name, std::ios::binary) << bytes;
    return (path / name).string();
  }
};

/// The bytes of `value`, in little- or big-endian order.
template <typename T>
std::string
bytesOf(T value, bool big_endian = false)
{
  std::string bytes(sizeof(T), '\0');
  std::memcpy(bytes.data(), &value, sizeof(T));
  const std::uint16_t probe = 1;
  const bool host_little = *reinterpret_cast<const std::uint8_t*>(&probe) == 1;
  if (big_endian == host_little)
    std::reverse(bytes.begin(), bytes.end());
  return bytes;
}

template <typename Fn>
std::string
errorOf(Fn&& fn)
{
  try {
    fn();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}
} // namespace

TEST(PlyReader, AsciiWithExtraPropertiesAndFaces)
{
  TempDir dir;
  const std::string path = dir.write("mesh.ply",
                                     "ply\nformat ascii 1.0\ncomment made by hand\n"
                                     "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                                     "property uchar red\nproperty float nx\n"
                                     "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                                     "1.5 -2 3e-1 255 0.5\n"
                                     "+4 5.25 -6 0 1\n"
                                     "nan 0 0 7 0\n"
                                     "3 0 1 2\n");
  const auto cloud = readPlyVertices(path);
  ASSERT_EQ(cloud->size(), 3u);
  EXPECT_EQ(cloud->width, 3u);
  EXPECT_EQ(cloud->height, 1u);
  EXPECT_FLOAT_EQ((*cloud)[0].x, 1.5f);
  EXPECT_FLOAT_EQ((*cloud)[0].y, -2.0f);
  EXPECT_FLOAT_EQ((*cloud)[0].z, 0.3f);
  EXPECT_FLOAT_EQ((*cloud)[1].x, 4.0f);
  EXPECT_FLOAT_EQ((*cloud)[1].y, 5.25f);
  EXPECT_FLOAT_EQ((*cloud)[1].z, -6.0f);
  EXPECT_TRUE(std::isnan((*cloud)[2].x)) << "kept as it is";
  EXPECT_FALSE(cloud->is_dense);
}

TEST(PlyReader, BinaryLittleEndianOfMixedTypesAfterAnotherElement)
{
  TempDir dir;
  // An element with a list before the vertices, then z before x, x a double, y an int16,
  // z a uint8, and a property between them.
  std::string bytes = "ply\r\nformat binary_little_endian 1.0\r\n"
                      "element camera 2\r\nproperty list uchar float view\r\n"
                      "element vertex 2\r\nproperty uint8 z\r\nproperty float64 x\r\nproperty int32 skip\r\n"
                      "property int16 y\r\nend_header\r\n";
  bytes += bytesOf<std::uint8_t>(2) + bytesOf(1.0f) + bytesOf(2.0f);  // camera 0: 2 items
  bytes += bytesOf<std::uint8_t>(0);                                   // camera 1: empty list
  bytes += bytesOf<std::uint8_t>(200) + bytesOf(-1.25) + bytesOf<std::int32_t>(99) + bytesOf<std::int16_t>(-300);
  bytes += bytesOf<std::uint8_t>(7) + bytesOf(1e3) + bytesOf<std::int32_t>(0) + bytesOf<std::int16_t>(12);
  const auto cloud = readPlyVertices(dir.write("mixed.ply", bytes));
  ASSERT_EQ(cloud->size(), 2u);
  EXPECT_FLOAT_EQ((*cloud)[0].x, -1.25f);
  EXPECT_FLOAT_EQ((*cloud)[0].y, -300.0f);
  EXPECT_FLOAT_EQ((*cloud)[0].z, 200.0f);
  EXPECT_FLOAT_EQ((*cloud)[1].x, 1000.0f);
  EXPECT_FLOAT_EQ((*cloud)[1].y, 12.0f);
  EXPECT_FLOAT_EQ((*cloud)[1].z, 7.0f);
  EXPECT_TRUE(cloud->is_dense);
}

TEST(PlyReader, BinaryBigEndianFloats)
{
  TempDir dir;
  std::string bytes = "ply\nformat binary_big_endian 1.0\nelement vertex 2\nproperty float x\n"
                      "property float y\nproperty float z\nend_header\n";
  for (float v : {0.5f, -1.0f, 2.0f, 3.0f, 4.5f, -6.0f})
    bytes += bytesOf(v, /*big_endian=*/true);
  const auto cloud = readPlyVertices(dir.write("big.ply", bytes));
  ASSERT_EQ(cloud->size(), 2u);
  EXPECT_FLOAT_EQ((*cloud)[0].x, 0.5f);
  EXPECT_FLOAT_EQ((*cloud)[0].y, -1.0f);
  EXPECT_FLOAT_EQ((*cloud)[1].z, -6.0f);
}

TEST(PlyReader, BadFilesGiveErrorsNamingTheFile)
{
  TempDir dir;
  const std::string xyz = "property float x\nproperty float y\nproperty float z\n";
  struct Case
  {
    std::string name, bytes, expected;
    bool input_error;  ///< InputError (content) rather than IoError (corrupt file)
  };
  const std::string binary_header = "ply\nformat binary_little_endian 1.0\nelement vertex 2\n" + xyz + "end_header\n";
  const std::vector<Case> cases = {
      {"empty.ply", "", "empty file", false},
      {"text.ply", "hello\nworld\n", "'ply'", false},
      {"noend.ply", "ply\nformat ascii 1.0\nelement vertex 1\n" + xyz, "end_header", false},
      {"format.ply", "ply\nformat binary_middle_endian 1.0\nelement vertex 1\n" + xyz + "end_header\n", "format",
       false},
      {"keyword.ply", "ply\nformat ascii 1.0\nelement vertex 1\n" + xyz + "colour red\nend_header\n1 2 3\n",
       "unknown keyword", false},
      {"truncated.ply", binary_header + std::string(12, '\0') + std::string(5, '\0'), "truncated", false},
      {"huge.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000000\n" + xyz + "end_header\n" +
                       std::string(24, '\0'),
       "4000000000000 vertices", false},
      {"short_ascii.ply", "ply\nformat ascii 1.0\nelement vertex 2\n" + xyz + "end_header\n1 2 3\n4 5\n",
       "truncated", false},
      {"word.ply", "ply\nformat ascii 1.0\nelement vertex 1\n" + xyz + "end_header\n1 two 3\n", "'two'", false},
      {"noz.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n",
       "'z'", true},
      {"listx.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty list uchar float x\nproperty float y\n"
                    "property float z\nend_header\n1 1 2 3\n",
       "list", true},
      {"novertex.ply", "ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int i\nend_header\n", "vertex",
       true},
      {"zero.ply", "ply\nformat ascii 1.0\nelement vertex 0\n" + xyz + "end_header\n", "no points", true},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = dir.write(c.name, c.bytes);
    if (c.input_error)
      EXPECT_THROW(readPlyVertices(path), InputError);
    else
      EXPECT_THROW(readPlyVertices(path), IoError);
    const std::string message = errorOf([&] { readPlyVertices(path); });
    EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << message;
    EXPECT_NE(message.find(c.expected), std::string::npos) << message;
  }
  EXPECT_THROW(readPlyVertices(dir / "missing.ply"), IoError);
  EXPECT_THROW(readPlyVertices(dir.path.string()), IoError);
}

TEST(PlyReader, MangledFilesGiveOnlyDocumentedErrors)
{
  // Byte flips, truncations and inserted digits in a valid ASCII and a valid binary file: the
  // reader returns a cloud or throws InputError / IoError, never anything else (and, under the
  // sanitizer build, never reads out of bounds).
  TempDir dir;
  std::string binary = "ply\nformat binary_little_endian 1.0\nelement face 1\nproperty list uchar int vertex_indices\n"
                       "element vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  binary += bytesOf<std::uint8_t>(3) + bytesOf<std::int32_t>(0) + bytesOf<std::int32_t>(1) + bytesOf<std::int32_t>(2);
  for (int k = 0; k < 9; ++k)
    binary += bytesOf(static_cast<float>(k));
  const std::string ascii = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                            "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                            "0 1 2\n3 4 5\n6 7 8\n3 0 1 2\n";
  std::uint32_t state = 12345;
  auto random = [&](std::uint32_t bound) {
    state = state * 1664525u + 1013904223u;
    return (state >> 8) % bound;
  };
  int read = 0, refused = 0;
  for (const std::string& original : {binary, ascii})
    for (int trial = 0; trial < 400; ++trial) {
      std::string bytes = original;
      switch (trial % 3) {
      case 0: bytes[random(bytes.size())] = static_cast<char>(random(256)); break;
      case 1: bytes.resize(random(bytes.size())); break;
      default: bytes.insert(random(bytes.size()), std::string(1 + random(3), static_cast<char>('0' + random(10))));
      }
      const std::string path = dir.write("mangled.ply", bytes);
      try {
        const auto cloud = readPlyVertices(path);
        EXPECT_EQ(cloud->size(), std::size_t(cloud->width) * cloud->height);
        ++read;
      } catch (const InputError&) {
        ++refused;
      } catch (const IoError&) {
        ++refused;
      } catch (const std::exception& e) {
        ADD_FAILURE() << "undocumented exception: " << e.what();
      }
    }
  EXPECT_GT(read, 0);
  EXPECT_GT(refused, 0);
}
