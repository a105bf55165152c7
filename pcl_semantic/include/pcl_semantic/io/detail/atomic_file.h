#pragma once
/// \file atomic_file.h
/// Outputs are complete or absent: write to a temporary file beside the target, then rename.
/// A set of files that belong together (a tool's OUTDIR) is written into a temporary directory
/// beside the target directory and renamed onto it as a whole (AtomicDirectory).

#include <functional>
#include <string>
#include <vector>

namespace pcl_semantic
{
/// Calls write(tmp_path) to produce the file at a temporary path in the same directory, then
/// renames it onto final_path (atomic on POSIX). If write throws or returns false, the temporary
/// file is removed and IoError is thrown (InputError and IoError from write pass unchanged,
/// other std::exceptions become IoError naming final_path); final_path is never left
/// half-written.
void
writeFileAtomically(const std::string& final_path,
                    const std::function<bool(const std::string& tmp_path)>& write);

/// Tells which entries of an existing output directory an earlier run of the same tool wrote
/// (by file name). Only a directory holding nothing else is replaced: anything else in it is
/// the user's, and is never deleted.
using OutputNamePredicate = std::function<bool(const std::string& file_name)>;

/// A directory of outputs written as one. The constructor checks the target and creates an
/// empty hidden directory beside it (same parent, so the final rename stays on one file
/// system); the caller writes every output into path(); commit() puts the whole set in place:
/// - `dir` absent: path() is renamed to `dir` (atomic);
/// - `dir` holds an older set: the two are exchanged with one renameat2(RENAME_EXCHANGE)
///   where the file system supports it, else `dir` is moved aside, path() renamed onto it and
///   the old set deleted; if that rename fails, the old set is moved back;
/// - in every case the old set is deleted only once the new one is in place.
/// Without commit() (an exception, an early return) the destructor removes path() and the
/// parent directories the constructor created, so a failed run leaves the old complete set, or
/// nothing, never a mix. Only a killed process leaves its hidden `.NAME.tmp-PID-N` behind.
class AtomicDirectory
{
public:
  /// Throws IoError naming `dir` when it is a file, holds an entry for which is_output is false
  /// (naming the entry), or the temporary directory cannot be created (parent not writable).
  /// Missing parents of `dir` are created. A symbolic link is followed to the real directory.
  AtomicDirectory(const std::string& dir, OutputNamePredicate is_output);
  ~AtomicDirectory();
  AtomicDirectory(const AtomicDirectory&) = delete;
  AtomicDirectory&
  operator=(const AtomicDirectory&) = delete;

  /// The temporary directory that receives the outputs.
  const std::string&
  path() const { return tmp_; }
  /// path() / name.
  std::string
  file(const std::string& name) const;
  /// `message` with path() replaced by the target directory, so that an error while writing
  /// names the output the user asked for, not the temporary directory.
  std::string
  inTargetTerms(const std::string& message) const;
  /// Puts the written set in place of `dir` (see the class comment). Throws IoError, leaving
  /// the old set in place, if `dir` meanwhile got an entry that is not an output or a rename
  /// fails.
  void
  commit();

private:
  std::string dir_, tmp_;
  OutputNamePredicate is_output_;
  std::vector<std::string> created_parents_; ///< deepest first, removed again on failure
  bool committed_ = false;
};

/// Convenience form: fill(tmp_dir) writes the outputs, then they are committed together.
/// Exceptions from fill propagate after the temporary directory is removed (an IoError with
/// its message in target terms, see AtomicDirectory::inTargetTerms).
void
writeDirectoryAtomically(const std::string& dir, const OutputNamePredicate& is_output,
                         const std::function<void(const std::string& tmp_dir)>& fill);
} // namespace pcl_semantic
