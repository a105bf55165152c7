#include <pcl_semantic/io/atomic_file.h>
#include <pcl_semantic/common/errors.h>

#include <cstdio>
#include <filesystem>
#include <unistd.h>

namespace pcl_semantic
{
void
writeFileAtomically(const std::string& final_path,
                    const std::function<bool(const std::string& tmp_path)>& write)
{
  namespace fs = std::filesystem;
  const fs::path target(final_path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw IoError(final_path + ": output directory '" + dir.string() +
                  (fs::exists(dir, ec) ? "' is not a directory" : "' does not exist"));
  // Same directory so rename() stays on one file system; pid keeps parallel writers apart.
  const fs::path tmp = dir / ("." + target.filename().string() + ".tmp" + std::to_string(::getpid()));
  bool ok = false;
  try {
    ok = write(tmp.string());
  }
  catch (...) {
    fs::remove(tmp, ec);
    throw;
  }
  if (!ok || !fs::exists(tmp, ec)) {
    fs::remove(tmp, ec);
    throw IoError(final_path + ": could not be written (is the directory writable?)");
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw IoError(final_path + ": could not be written: " + ec.message());
  }
}
} // namespace pcl_semantic
