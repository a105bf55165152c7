#pragma once
/// \file atomic_file.h
/// Outputs are complete or absent: write to a temporary file beside the target, then rename.

#include <functional>
#include <string>

namespace pcl_semantic
{
/// Calls write(tmp_path) to produce the file at a temporary path in the same directory, then
/// renames it onto final_path (atomic on POSIX). If write throws or returns false, the temporary
/// file is removed and IoError is thrown; final_path is never left half-written.
void
writeFileAtomically(const std::string& final_path,
                    const std::function<bool(const std::string& tmp_path)>& write);
} // namespace pcl_semantic
