#include <pcl_semantic/io/detail/json_writer.h>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace pcl_semantic
{
namespace
{
/// Length of the well-formed UTF-8 sequence at s[i], or 0 if there is none (RFC 3629: no
/// overlong forms, no surrogates, nothing above U+10FFFF).
std::size_t
utf8Length(const std::string& s, std::size_t i)
{
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = byte(i);
  std::size_t n;
  unsigned char lo = 0x80, hi = 0xBF; // allowed range of the second byte
  if (c >= 0xC2 && c <= 0xDF)
    n = 2;
  else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    lo = c == 0xE0 ? 0xA0 : 0x80;
    hi = c == 0xED ? 0x9F : 0xBF;
  }
  else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    lo = c == 0xF0 ? 0x90 : 0x80;
    hi = c == 0xF4 ? 0x8F : 0xBF;
  }
  else
    return 0;
  if (i + n > s.size() || byte(i + 1) < lo || byte(i + 1) > hi)
    return 0;
  for (std::size_t k = 2; k < n; ++k)
    if (byte(i + k) < 0x80 || byte(i + k) > 0xBF)
      return 0;
  return n;
}
} // namespace

std::string
jsonString(const std::string& text)
{
  std::string out = "\"";
  for (std::size_t i = 0; i < text.size();) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c >= 0x80) {
      const std::size_t n = utf8Length(text, i);
      out += n ? text.substr(i, n) : std::string("\\ufffd");
      i += n ? n : 1;
      continue;
    }
    switch (c) {
    case '"': out += "\\\""; break;
    case '\\': out += "\\\\"; break;
    case '\b': out += "\\b"; break;
    case '\f': out += "\\f"; break;
    case '\n': out += "\\n"; break;
    case '\r': out += "\\r"; break;
    case '\t': out += "\\t"; break;
    default:
      if (c < 0x20) { // the other control characters have no short form
        char buf[8];
        std::snprintf(buf, sizeof(buf), "\\u%04x", c);
        out += buf;
      }
      else
        out += static_cast<char>(c);
    }
    ++i;
  }
  return out + "\"";
}

std::string
jsonNumber(double value, int precision)
{
  if (!std::isfinite(value))
    return "null"; // JSON has no NaN or infinity
  std::ostringstream out;
  out.imbue(std::locale::classic()); // a decimal point, whatever the user's locale
  out.precision(precision);
  out << value;
  return out.str();
}

void
JsonWriter::separate()
{
  if (stack_.empty())
    return;
  Level& level = stack_.back();
  if (!level.empty)
    out_ << ",";
  if (level.compact)
    out_ << (level.empty ? "" : " ");
  else
    out_ << "\n" << std::string(2 * stack_.size(), ' ');
  level.empty = false;
}

void
JsonWriter::beforeValue()
{
  if (stack_.empty()) {
    if (wrote_top_)
      throw std::logic_error("JsonWriter: a second top-level value");
    wrote_top_ = true;
    return;
  }
  if (stack_.back().object) {
    if (!key_pending_)
      throw std::logic_error("JsonWriter: a value in an object needs a key");
    key_pending_ = false;
    return;
  }
  separate();
}

JsonWriter&
JsonWriter::raw(const std::string& text)
{
  beforeValue();
  out_ << text;
  return *this;
}

JsonWriter&
JsonWriter::key(const std::string& name)
{
  if (stack_.empty() || !stack_.back().object || key_pending_)
    throw std::logic_error("JsonWriter: key '" + name + "' outside an object or after a key");
  separate();
  out_ << jsonString(name) << ": ";
  key_pending_ = true;
  return *this;
}

JsonWriter&
JsonWriter::open(char bracket, bool object, bool compact)
{
  beforeValue();
  out_ << bracket;
  stack_.push_back({object, compact});
  return *this;
}

JsonWriter&
JsonWriter::close(char bracket, bool object)
{
  if (stack_.empty() || stack_.back().object != object || key_pending_)
    throw std::logic_error(std::string("JsonWriter: unbalanced '") + bracket + "'");
  const Level level = stack_.back();
  stack_.pop_back();
  if (!level.compact && !level.empty)
    out_ << "\n" << std::string(2 * stack_.size(), ' ');
  out_ << bracket;
  return *this;
}

JsonWriter&
JsonWriter::beginObject(bool compact) { return open('{', true, compact); }

JsonWriter&
JsonWriter::endObject() { return close('}', true); }

JsonWriter&
JsonWriter::beginArray(bool compact) { return open('[', false, compact); }

JsonWriter&
JsonWriter::endArray() { return close(']', false); }

JsonWriter&
JsonWriter::value(const std::string& text) { return raw(jsonString(text)); }

JsonWriter&
JsonWriter::value(double number) { return raw(jsonNumber(number, precision_)); }

JsonWriter&
JsonWriter::value(bool flag) { return raw(flag ? "true" : "false"); }

JsonWriter&
JsonWriter::null() { return raw("null"); }
} // namespace pcl_semantic
