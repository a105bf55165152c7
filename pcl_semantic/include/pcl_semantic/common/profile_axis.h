#pragma once
/// \file profile_axis.h
/// Which way an organized scan's profiles run: the scanner's vertical sweeps, one per column
/// (a rotating 2D scanner's usual layout, a Velodyne's after ProfileOrganizer) or per row (a
/// 3DTK pitching scan).

namespace pcl_semantic
{
/// Columns: profile i is column i (neighbours along it are rows j-1, j+1); Rows: profile j is
/// row j (neighbours are columns i-1, i+1).
enum class ProfileAxis { Columns, Rows };
} // namespace pcl_semantic
