#pragma once
/// \file ply_reader.h
/// The vertices of a PLY file (ASCII, binary little- or big-endian) as an unorganized cloud.
///
/// Our own reader rather than pcl::PLYReader, for the same reasons as the PCD header check:
/// every count of the header is checked against the bytes the file holds before anything is
/// allocated, any PLY scalar type of x, y, z is converted (char ... double, or int8 ...
/// float64), and every error is one line naming the file. Other vertex properties (normals,
/// colours, ...) and other elements (faces, ...) are skipped.

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <string>

namespace pcl_semantic
{
/// Reads the `vertex` element of the PLY file at `path`: width = vertex count, height = 1, in
/// file order, non-finite coordinates kept as they are (is_dense tells). Throws IoError
/// naming the file (missing, a directory, not PLY, unknown format or header line, truncated
/// data, a value that is not a number) or InputError naming the file (no vertex element, no
/// x, y or z property or one that is a list, no vertices).
pcl::PointCloud<pcl::PointXYZ>::Ptr
readPlyVertices(const std::string& path);
} // namespace pcl_semantic
