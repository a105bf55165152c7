#pragma once
/// \file json_writer.h
/// The one way the tools write JSON (report.json): strings escaped per RFC 8259 (quotes,
/// backslashes, control characters; invalid UTF-8 replaced by U+FFFD, since file names need
/// not be UTF-8), and non-finite numbers written as null, so every output parses.

#include <ostream>
#include <string>
#include <type_traits>
#include <vector>

namespace pcl_semantic
{
/// A JSON string literal, quotes included.
std::string
jsonString(const std::string& text);

/// A JSON number with `precision` significant digits, or null if not finite.
std::string
jsonNumber(double value, int precision = 6);

/// Streams one JSON value. Commas and indentation are its business: containers opened with
/// `compact = true` stay on one line ({"a": 1, "b": 2}), the others put each member on a line
/// of its own, indented by two spaces per level. Inside an object call key() before each value.
/// Misuse (a value without a key in an object, unbalanced end*()) throws std::logic_error.
class JsonWriter
{
public:
  explicit JsonWriter(std::ostream& out, int precision = 6) : out_(out), precision_(precision) {}

  JsonWriter&
  beginObject(bool compact = false);
  JsonWriter&
  endObject();
  JsonWriter&
  beginArray(bool compact = false);
  JsonWriter&
  endArray();
  JsonWriter&
  key(const std::string& name);

  JsonWriter&
  value(const std::string& text);
  JsonWriter&
  value(const char* text) { return value(std::string(text)); }
  JsonWriter&
  value(double number);
  JsonWriter&
  value(bool flag);
  /// Any integer type (bool excepted), written exactly.
  template <typename T, std::enable_if_t<std::is_integral_v<T> && !std::is_same_v<T, bool>, int> = 0>
  JsonWriter&
  value(T number)
  {
    if constexpr (std::is_signed_v<T>)
      return raw(std::to_string(static_cast<long long>(number)));
    else
      return raw(std::to_string(static_cast<unsigned long long>(number)));
  }
  JsonWriter&
  null();

  /// key(name).value(v) in one call.
  template <typename T>
  JsonWriter&
  member(const std::string& name, const T& v) { return key(name).value(v); }

  /// True once the top-level value is complete.
  bool
  done() const { return stack_.empty() && wrote_top_; }

private:
  struct Level
  {
    bool object, compact, empty = true;
  };
  /// Comma, line break and indent before a value (or a key, in an object).
  void
  separate();
  void
  beforeValue();
  JsonWriter&
  raw(const std::string& text);
  JsonWriter&
  open(char bracket, bool object, bool compact);
  JsonWriter&
  close(char bracket, bool object);

  std::ostream& out_;
  int precision_;
  std::vector<Level> stack_;
  bool key_pending_ = false;
  bool wrote_top_ = false;
};
} // namespace pcl_semantic
