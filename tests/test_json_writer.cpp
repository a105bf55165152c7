// The JSON writer of the tools' reports: escaping per RFC 8259, null for non-finite numbers,
// layout, and misuse. Output is parsed back with Python's json module, in strict mode (no raw
// control characters in strings, no NaN / Infinity constants, valid UTF-8 only).
#include <pcl_semantic/io/detail/json_writer.h>

#include "test_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

using namespace pcl_semantic;

namespace
{
/// Parses `json` strictly with Python; on success returns the value of "text" as UTF-8 bytes
/// and checks that "nan", "inf" and "minus_inf" came back as null. Empty optional message on
/// failure is reported through `error`.
bool
parseWithPython(const std::string& json, std::string& text, std::string& error)
{
  test_support::TempDir dir("json_writer");
  std::ofstream(dir / "in.json", std::ios::binary) << json;
  const std::string script =
      "import json, sys\n"
      "def refuse(c): raise ValueError('non-standard constant ' + c)\n"
      "d = json.load(open(sys.argv[1], encoding='utf-8'), parse_constant=refuse)\n"
      "for k in ('nan', 'inf', 'minus_inf'):\n"
      "    assert k in d and d[k] is None, (k, d.get(k))\n"
      "open(sys.argv[2], 'wb').write(d['text'].encode('utf-8'))\n";
  std::ofstream(dir / "check.py") << script;
  const std::string command = "python3 '" + (dir / "check.py") + "' '" + (dir / "in.json") + "' '" +
                              (dir / "text.bin") + "' 2>'" + (dir / "err") + "'";
  const int status = std::system(command.c_str());
  error = test_support::slurp(dir / "err");
  text = test_support::slurp(dir / "text.bin");
  return status == 0;
}

bool
havePython()
{
  return std::system("python3 -c 'import json' >/dev/null 2>&1") == 0;
}
} // namespace

TEST(JsonWriter, EscapesEveryCharacterThatNeedsIt)
{
  EXPECT_EQ(jsonString("plain"), "\"plain\"");
  EXPECT_EQ(jsonString("say \"hi\""), "\"say \\\"hi\\\"\"");
  EXPECT_EQ(jsonString("C:\\scans\\"), "\"C:\\\\scans\\\\\"");
  EXPECT_EQ(jsonString("a\nb\rc\td\be\ff"), "\"a\\nb\\rc\\td\\be\\ff\"");
  EXPECT_EQ(jsonString(std::string("\x01\x1f\x7f", 3)), "\"\\u0001\\u001f\x7f\"");
  EXPECT_EQ(jsonString(std::string("nul\0byte", 8)), "\"nul\\u0000byte\"");
  EXPECT_EQ(jsonString("/ stays"), "\"/ stays\"");
  // UTF-8 passes; bytes that are not UTF-8 (a Latin-1 file name) become U+FFFD.
  EXPECT_EQ(jsonString("caf\xc3\xa9 \xe2\x82\xac \xf0\x9d\x84\x9e"), "\"caf\xc3\xa9 \xe2\x82\xac \xf0\x9d\x84\x9e\"");
  EXPECT_EQ(jsonString("caf\xe9"), "\"caf\\ufffd\"");
  EXPECT_EQ(jsonString("\xc0\xaf \xed\xa0\x80 \xf4\x90\x80\x80 \xe2\x82"),
            "\"\\ufffd\\ufffd \\ufffd\\ufffd\\ufffd \\ufffd\\ufffd\\ufffd\\ufffd \\ufffd\\ufffd\"")
      << "overlong, surrogate, beyond U+10FFFF, truncated";
}

TEST(JsonWriter, NonFiniteNumbersAreNull)
{
  EXPECT_EQ(jsonNumber(std::numeric_limits<double>::quiet_NaN()), "null");
  EXPECT_EQ(jsonNumber(std::numeric_limits<double>::infinity()), "null");
  EXPECT_EQ(jsonNumber(-std::numeric_limits<double>::infinity()), "null");
  EXPECT_EQ(jsonNumber(0.25), "0.25");
  EXPECT_EQ(jsonNumber(1234567.0), "1.23457e+06");
  EXPECT_EQ(jsonNumber(1234567.0, 10), "1234567");
}

TEST(JsonWriter, OutputParsesBackStrictly)
{
  if (!havePython())
    GTEST_SKIP() << "python3 not found";
  const std::string text = std::string("quote \" backslash \\ newline \n return \r tab \t "
                                       "bell \x07 escape \x1b unit \x1f nul ") +
                           std::string(1, '\0') + " del \x7f caf\xc3\xa9 latin1 \xe9 end";
  std::ostringstream out;
  JsonWriter json(out);
  json.beginObject()
      .member("text", text)
      .member("nan", std::numeric_limits<double>::quiet_NaN())
      .member("inf", std::numeric_limits<double>::infinity())
      .member("minus_inf", -std::numeric_limits<float>::infinity())
      .member("count", std::size_t(3))
      .member("negative", -7)
      .member("ok", true);
  json.key("nested").beginArray(true).beginObject(true).member("\"key\"\n", 1.5).endObject().null().endArray();
  json.key("empty").beginArray().endArray();
  json.endObject();
  EXPECT_TRUE(json.done());
  std::string back, error;
  ASSERT_TRUE(parseWithPython(out.str(), back, error)) << error << "\n" << out.str();
  std::string expected = text;
  expected.replace(expected.find("\xe9 end"), 1, "\xef\xbf\xbd"); // U+FFFD in UTF-8
  EXPECT_EQ(back, expected);
}

TEST(JsonWriter, LayoutIsOneMemberPerLineUnlessCompact)
{
  std::ostringstream out;
  JsonWriter json(out);
  json.beginObject().member("a", 1).key("row").beginObject(true).member("x", 1).member("y", "z").endObject();
  json.key("list").beginArray().value(1).value(2).endArray().endObject();
  EXPECT_EQ(out.str(), "{\n  \"a\": 1,\n  \"row\": {\"x\": 1, \"y\": \"z\"},\n  \"list\": [\n    1,\n    2\n  ]\n}");
}

TEST(JsonWriter, MisuseIsALogicError)
{
  std::ostringstream out;
  JsonWriter object(out);
  object.beginObject();
  EXPECT_THROW(object.value(1), std::logic_error) << "a value in an object needs a key";
  EXPECT_THROW(object.endArray(), std::logic_error);
  object.key("k");
  EXPECT_THROW(object.key("again"), std::logic_error);
  EXPECT_THROW(object.endObject(), std::logic_error) << "a key without its value";
  JsonWriter top(out);
  top.value(1);
  EXPECT_THROW(top.value(2), std::logic_error);
  EXPECT_THROW(JsonWriter(out).key("k"), std::logic_error);
}
