#include <pcl_semantic/io/detail/atomic_file.h>
#include <pcl_semantic/common/errors.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <fcntl.h>
#include <filesystem>
#include <regex>
#include <system_error>
#include <unistd.h>

namespace fs = std::filesystem;

namespace pcl_semantic
{
namespace
{
/// ".NAME.tmpPID" is what writeFileAtomically leaves when killed while writing NAME.
bool
isLeftoverOf(const std::string& entry, const OutputNamePredicate& is_output)
{
  static const std::regex leftover("\\.(.+)\\.tmp[0-9]+");
  std::smatch m;
  return std::regex_match(entry, m, leftover) && is_output(m[1].str());
}

/// Throws IoError naming `dir` and the first entry that an earlier run did not write.
void
checkOnlyOutputs(const fs::path& dir, const OutputNamePredicate& is_output)
{
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (!is_output(name) && !isLeftoverOf(name, is_output))
      throw IoError(dir.string() + ": holds '" + name + "', which this tool did not write; "
                    "choose a new or empty output directory (it is replaced as a whole)");
  }
  if (ec)
    throw IoError(dir.string() + ": cannot be listed: " + ec.message());
}

/// The user's path without a trailing separator; ".", ".." and links resolved, as the last
/// component is what gets renamed.
fs::path
targetPath(const std::string& dir)
{
  std::error_code ec;
  fs::path p = fs::path(dir).lexically_normal();
  if (p.filename().empty() && p.has_parent_path())
    p = p.parent_path();
  if (fs::is_symlink(p, ec)) {
    p = fs::canonical(p, ec);
    if (ec)
      throw IoError(dir + ": is a symbolic link to nowhere");
  }
  if (p.empty() || p.filename() == "." || p.filename() == "..")
    p = fs::weakly_canonical(p.empty() ? fs::path(".") : p, ec);
  if (p.filename().empty() || p == p.root_path())
    throw IoError(dir + ": cannot be replaced (use a named output directory)");
  return p;
}

/// Swaps two directories in one step; false where the file system cannot (then nothing moved).
bool
exchange(const fs::path& a, const fs::path& b)
{
#if defined(__linux__) && defined(RENAME_EXCHANGE)
  if (::renameat2(AT_FDCWD, a.c_str(), AT_FDCWD, b.c_str(), RENAME_EXCHANGE) == 0)
    return true;
  if (errno != EINVAL && errno != ENOSYS && errno != EOPNOTSUPP && errno != ENOTSUP)
    throw IoError(b.string() + ": cannot be replaced: " + std::generic_category().message(errno));
#endif
  (void)a;
  (void)b;
  return false;
}

/// parent/.NAME<kind><pid>-<n>, naming no entry yet (pid and a counter keep writers apart).
fs::path
uniqueSibling(const fs::path& parent, const std::string& name, const char* kind)
{
  static std::atomic<unsigned> counter{0};
  std::error_code ec;
  for (;;) {
    const fs::path p = parent / ("." + name + kind + std::to_string(::getpid()) + "-" +
                                 std::to_string(counter++));
    if (!fs::exists(fs::symlink_status(p, ec)))
      return p;
  }
}
} // namespace

void
writeFileAtomically(const std::string& final_path,
                    const std::function<bool(const std::string& tmp_path)>& write)
{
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
  catch (const InputError&) {
    fs::remove(tmp, ec);
    throw;
  }
  catch (const IoError&) {
    fs::remove(tmp, ec);
    throw;
  }
  catch (const std::exception& e) {
    // A writer's own exception (PCL throws pcl::IOException when the disk is full) becomes
    // the one error policy: IoError naming the file.
    fs::remove(tmp, ec);
    std::string why = e.what();
    why.erase(0, std::min(why.find_first_not_of(": "), why.size()));
    throw IoError(final_path + ": could not be written: " + why);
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

AtomicDirectory::AtomicDirectory(const std::string& dir, OutputNamePredicate is_output)
: is_output_(std::move(is_output))
{
  const fs::path target = targetPath(dir);
  dir_ = target.string();
  std::error_code ec;
  const fs::file_status status = fs::status(target, ec);
  if (fs::exists(status) && !fs::is_directory(status))
    throw IoError(dir + ": exists and is not a directory");
  if (fs::is_directory(status))
    checkOnlyOutputs(target, is_output_);
  // Missing parents are made (as create_directories did before), and removed again on failure.
  const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
  for (fs::path p = parent; !p.empty() && p != p.parent_path(); p = p.parent_path()) {
    if (!fs::exists(fs::symlink_status(p, ec)))
      created_parents_.push_back(p.string());
    else if (!fs::is_directory(p, ec))
      throw IoError(dir + ": cannot be created, '" + p.string() + "' is not a directory");
  }
  fs::create_directories(parent, ec);
  if (ec)
    throw IoError(dir + ": cannot create the output directory: " + ec.message());
  const fs::path tmp = uniqueSibling(parent, target.filename().string(), ".tmp-");
  if (!fs::create_directory(tmp, ec)) {
    for (const auto& p : created_parents_)
      fs::remove(p, ec);
    throw IoError(dir + ": cannot create the output directory (is '" + parent.string() +
                  "' writable?)");
  }
  tmp_ = tmp.string();
}

AtomicDirectory::~AtomicDirectory()
{
  if (committed_)
    return;
  std::error_code ec;
  fs::remove_all(tmp_, ec);
  for (const auto& p : created_parents_) // deepest first; only empty ones go
    fs::remove(p, ec);
}

std::string
AtomicDirectory::file(const std::string& name) const
{
  return (fs::path(tmp_) / name).string();
}

std::string
AtomicDirectory::inTargetTerms(const std::string& message) const
{
  std::string text = message;
  for (std::size_t at = text.find(tmp_); at != std::string::npos; at = text.find(tmp_, at + dir_.size()))
    text.replace(at, tmp_.size(), dir_);
  return text;
}

void
AtomicDirectory::commit()
{
  const fs::path target(dir_), tmp(tmp_);
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(target, ec))) {
    fs::rename(tmp, target, ec);
    if (ec)
      throw IoError(dir_ + ": could not be written: " + ec.message());
    committed_ = true;
    return;
  }
  checkOnlyOutputs(target, is_output_); // it may have changed while the outputs were made
  if (exchange(tmp, target)) {
    committed_ = true;
    fs::remove_all(tmp, ec); // now the old set; a leftover is hidden and harmless
    return;
  }
  // No atomic exchange here: move the old set aside, never delete it before the new one is in.
  const fs::path old = uniqueSibling(target.parent_path(), target.filename().string(), ".old-");
  fs::rename(target, old, ec);
  if (ec)
    throw IoError(dir_ + ": cannot be replaced: " + ec.message());
  fs::rename(tmp, target, ec);
  if (ec) {
    std::error_code back;
    fs::rename(old, target, back);
    throw IoError(dir_ + ": cannot be replaced: " + ec.message());
  }
  committed_ = true;
  fs::remove_all(old, ec);
}

void
writeDirectoryAtomically(const std::string& dir, const OutputNamePredicate& is_output,
                         const std::function<void(const std::string& tmp_dir)>& fill)
{
  AtomicDirectory out(dir, is_output);
  try {
    fill(out.path());
  }
  catch (const IoError& e) {
    throw IoError(out.inTargetTerms(e.what()));
  }
  out.commit();
}
} // namespace pcl_semantic
