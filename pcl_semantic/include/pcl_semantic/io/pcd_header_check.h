#pragma once
/// \file pcd_header_check.h
/// Our own look at a .pcd header before pcl::PCDReader sees the file.

#include <string>
#include <vector>

namespace pcl_semantic
{
/// Checks that the header of the .pcd file at `path` is complete and describes no more data
/// than the file can hold, so that pcl::PCDReader never allocates or reads by a garbled header
/// (PCL 1.13's readHeader sizes its buffer from WIDTH x HEIGHT x point size before checking
/// anything: a few hundred fuzzed bytes asked it for a terabyte). Throws IoError naming the
/// file and the problem: missing or repeated key, FIELDS / SIZE / TYPE / COUNT disagreeing,
/// a size or type PCD does not have, WIDTH x HEIGHT != POINTS, an unknown DATA encoding, or
/// fewer data bytes than the points need (binary), than one per value (ascii) or than an LZF
/// stream can expand to (binary_compressed). Returns the field names.
std::vector<std::string>
checkPcdHeader(const std::string& path);
} // namespace pcl_semantic
