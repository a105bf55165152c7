#pragma once
/// \file errors.h
/// The one error policy of pcl_semantic: library entry points throw InputError (bad input,
/// with a message naming the input and what is wrong) or IoError (a file could not be read or
/// written). Apps catch both, print one line and exit non-zero. Nothing is half-written: see
/// atomic_file.h.

#include <stdexcept>
#include <string>

namespace pcl_semantic
{
/// Bad input data or parameters: empty cloud, unorganized where organized is required, ...
class InputError : public std::runtime_error
{
public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

/// A file is missing, unreadable, corrupt, or cannot be written.
class IoError : public std::runtime_error
{
public:
  explicit IoError(const std::string& what) : std::runtime_error(what) {}
};
} // namespace pcl_semantic
