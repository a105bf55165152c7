#include <tool_support/settings.h>

#include <pcl_semantic/io/detail/json_writer.h>
#include <pcl_semantic/registration/icp_search_mode.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace pcl_semantic
{
namespace
{
std::string
trim(const std::string& text)
{
  const std::size_t first = text.find_first_not_of(" \t\r");
  if (first == std::string::npos)
    return "";
  return text.substr(first, text.find_last_not_of(" \t\r") - first + 1);
}

/// "a, b or c"
std::string
either(const std::vector<std::string>& choices)
{
  std::string text;
  for (std::size_t i = 0; i < choices.size(); ++i)
    text += (i == 0 ? "" : i + 1 == choices.size() ? " or " : ", ") + choices[i];
  return text;
}

/// Parses a finite number (the whole text); false otherwise.
bool
parseNumber(const std::string& text, double& value)
{
  char* end = nullptr;
  value = std::strtod(text.c_str(), &end);
  return !text.empty() && end != text.c_str() && *end == '\0' && std::isfinite(value);
}

std::string
keyNames(const std::vector<SettingKey>& keys)
{
  std::string names;
  for (const auto& k : keys)
    names += (names.empty() ? "" : ", ") + k.name;
  return names;
}
} // namespace

std::string
settingNumber(double value)
{
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", value);
  return buf;
}

void
checkSettingValue(const SettingKey& key, const std::string& subject, const std::string& value)
{
  double number = 0;
  switch (key.type) {
  case SettingKey::Type::Boolean:
    if (value != "true" && value != "false")
      throw UsageError(subject + " expects true or false, got '" + value + "'");
    return;
  case SettingKey::Type::Number:
  case SettingKey::Type::Integer:
    if (!parseNumber(value, number))
      throw UsageError(subject + " expects a number, got '" + value + "'");
    if (key.type == SettingKey::Type::Integer && number != std::floor(number))
      throw UsageError(subject + " expects a whole number, got '" + value + "'");
    if (number < key.min || number > key.max)
      throw UsageError(subject + " must lie in [" + settingNumber(key.min) + ", " + settingNumber(key.max) +
                       "], got " + value);
    return;
  case SettingKey::Type::Choice:
    for (const auto& choice : key.choices)
      if (value == choice)
        return;
    throw UsageError(subject + " must be " + either(key.choices) + ", got '" + value + "'");
  case SettingKey::Type::Text:
    if (key.check)
      key.check(subject, value);
    return;
  }
}

std::map<std::string, std::pair<std::string, int>>
readSettingsFile(const std::string& path, const std::vector<SettingKey>& keys)
{
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw UsageError("--config " + path + (std::filesystem::exists(path, ec) ? ": not a regular file" : ": no such file"));
  std::ifstream in(path);
  if (!in)
    throw UsageError("--config " + path + ": cannot read it");
  std::map<std::string, std::pair<std::string, int>> entries;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::string at = path + ":" + std::to_string(number) + ": ";
    const std::string content = trim(line.substr(0, line.find('#')));
    if (content.empty())
      continue;
    const std::size_t equals = content.find('=');
    if (equals == std::string::npos)
      throw UsageError(at + "expected 'key = value', got '" + content + "'");
    const std::string name = trim(content.substr(0, equals)), value = trim(content.substr(equals + 1));
    if (name.empty())
      throw UsageError(at + "expected 'key = value', got '" + content + "'");
    const SettingKey* key = nullptr;
    for (const auto& k : keys)
      if (k.name == name)
        key = &k;
    if (const auto gone = removedSettingKeys().find(name); !key && gone != removedSettingKeys().end())
      throw UsageError(at + gone->second);
    if (!key)
      throw UsageError(at + "unknown key '" + name + "' (this tool's keys: " + keyNames(keys) + ")");
    const auto earlier = entries.find(name);
    if (earlier != entries.end())
      throw UsageError(at + "key '" + name + "' given twice (first on line " + std::to_string(earlier->second.second) +
                       ")");
    if (value.empty())
      throw UsageError(at + name + " has no value");
    checkSettingValue(*key, at + name, value);
    entries[name] = {value, number};
  }
  if (in.bad())
    throw UsageError("--config " + path + ": cannot read it");
  return entries;
}

Settings::Settings(std::vector<SettingKey> keys, const CommandLine& cl) : keys_(std::move(keys))
{
  file_ = cl.get("--config", "");
  if (cl.has("--config"))
    for (const auto& [name, entry] : readSettingsFile(file_, keys_))
      given_[name] = {entry.first, file_ + ":" + std::to_string(entry.second) + ": " + name, false};
  for (const auto& k : keys_) {
    if (k.flag.empty() || !cl.has(k.flag))
      continue;
    const std::string value = k.flag_sets.empty() ? cl.get(k.flag, "") : k.flag_sets;
    checkSettingValue(k, k.flag, value);
    given_[k.name] = {value, k.flag, true};
  }
}

const SettingKey&
Settings::key(const std::string& name) const
{
  for (const auto& k : keys_)
    if (k.name == name)
      return k;
  throw std::logic_error("Settings: no key '" + name + "'");
}

const Settings::Given*
Settings::find(const std::string& name) const
{
  key(name); // a typo in a tool is its bug, not the user's
  const auto it = given_.find(name);
  return it == given_.end() ? nullptr : &it->second;
}

bool
Settings::given(const std::string& name) const
{
  return find(name) != nullptr;
}

std::string
Settings::text(const std::string& name, const std::string& fallback) const
{
  const Given* g = find(name);
  return g ? g->value : fallback;
}

bool
Settings::boolean(const std::string& name, bool fallback) const
{
  const Given* g = find(name);
  return g ? g->value == "true" : fallback;
}

double
Settings::number(const std::string& name, double fallback) const
{
  const Given* g = find(name);
  return g ? std::strtod(g->value.c_str(), nullptr) : fallback; // checked when read
}

int
Settings::integer(const std::string& name, int fallback) const
{
  return static_cast<int>(number(name, fallback));
}

std::string
Settings::where(const std::string& name) const
{
  const Given* g = find(name);
  return g ? g->where : "";
}

std::string
Settings::quote(const std::string& name) const
{
  const Given* g = find(name);
  if (!g)
    return "";
  if (!g->flag)
    return g->where + " = " + g->value;
  return key(name).flag_sets.empty() ? g->where + " " + g->value : g->where;
}

std::string
Settings::source(const std::string& name, bool paper) const
{
  const Given* g = find(name);
  if (g)
    return g->flag ? "flag" : "config";
  return paper && key(name).paper ? "paper" : "default";
}

void
Settings::writeJson(JsonWriter& json, const std::map<std::string, std::string>& in_effect, bool paper) const
{
  json.key("settings").beginObject();
  json.member("config_file", file_); // "" = none (the report holds no null: see test_map_quality)
  json.member("precedence", "defaults < paper preset < config file < flags");
  json.key("values").beginObject();
  for (const auto& k : keys_) {
    const auto it = in_effect.find(k.name);
    if (it == in_effect.end())
      throw std::logic_error("Settings::writeJson: no value for '" + k.name + "'");
    double number = 0;
    json.key(k.name);
    if (k.type == SettingKey::Type::Boolean)
      json.value(it->second == "true");
    else if ((k.type == SettingKey::Type::Number || k.type == SettingKey::Type::Integer) &&
             parseNumber(it->second, number))
      json.value(number);
    else
      json.value(it->second);
  }
  json.endObject();
  json.key("from").beginObject(true);
  for (const auto& k : keys_)
    json.member(k.name, source(k.name, paper));
  json.endObject().endObject();
}

std::string
Settings::describe(const std::map<std::string, std::string>& in_effect, bool paper) const
{
  std::string text = "settings (defaults < paper preset < config file < flags; config file: " +
                     (file_.empty() ? std::string("none") : file_) + "):\n";
  for (const auto& k : keys_) {
    const auto it = in_effect.find(k.name);
    text += "  " + k.name + " = " + (it == in_effect.end() ? std::string("?") : it->second) + "  # " +
            source(k.name, paper) + "\n";
  }
  return text;
}

std::set<std::string>
settingSwitches(const std::vector<SettingKey>& keys, std::set<std::string> other_switches)
{
  for (const auto& k : keys)
    if (!k.flag.empty() && !k.flag_sets.empty())
      other_switches.insert(k.flag);
  return other_switches;
}

std::set<std::string>
settingOptions(const std::vector<SettingKey>& keys, std::set<std::string> other_options)
{
  other_options.insert("--config");
  for (const auto& k : keys)
    if (!k.flag.empty() && k.flag_sets.empty())
      other_options.insert(k.flag);
  return other_options;
}

std::string
movedToSettingsFile(const std::string& flag, const std::string& key_line)
{
  return flag + " is now the settings file key `" + key_line + "` (--config FILE; see README, Settings files)";
}

std::map<std::string, std::string>
movedToSettingsFile(const std::map<std::string, std::string>& flag_to_key_line)
{
  std::map<std::string, std::string> removed;
  for (const auto& [flag, line] : flag_to_key_line)
    removed[flag] = movedToSettingsFile(flag, line);
  return removed;
}

void
checkSchedule(const std::string& subject, const std::string& value)
{
  parseDistanceSchedule(subject, value);
}

void
checkSearch(const std::string& subject, const std::string& value)
{
  if (value == "cached")
    throw UsageError(subject + " = cached: " + kSearchCachedRemoved);
  if (value != "approximate" && value != "exact")
    throw UsageError(subject + " must be approximate or exact, got '" + value + "'");
}

void
checkRobotBox(const std::string& subject, const std::string& value)
{
  if (value != "none")
    parseRobotBox(subject, value);
}

std::vector<SettingKey>
sharedSettingKeys()
{
  using T = SettingKey::Type;
  std::vector<SettingKey> keys(9);
  keys[0] = {"paper", T::Boolean, 0, 0, {}, nullptr, "--paper", "true", false};
  keys[1] = {"metric", T::Choice, 0, 0, {"point-to-plane", "point-to-point"}, nullptr, "--metric", "", true};
  keys[2] = {"semantic", T::Boolean, 0, 0, {}, nullptr, "--no-semantic", "false", false};
  keys[3] = {"robot_box", T::Text, 0, 0, {}, checkRobotBox, "--robot-box", "", false};
  keys[4] = {"search", T::Text, 0, 0, {}, checkSearch, "", "", true};
  keys[5] = {"max_iterations", T::Integer, 1, 100000, {}, nullptr, "", "", false};
  keys[6] = {"schedule", T::Text, 0, 0, {}, checkSchedule, "", "", true};
  keys[7] = {"profile_axis", T::Choice, 0, 0, {"columns", "rows"}, nullptr, "", "", false};
  keys[8] = {"artefacts", T::Boolean, 0, 0, {}, nullptr, "", "", false};
  return keys;
}

std::map<std::string, std::string>
sharedRemovedFlags()
{
  std::map<std::string, std::string> removed =
      movedToSettingsFile({{"--exact", "search = exact"},
                           {"--max-iterations", "max_iterations = N"},
                           {"--schedule", "schedule = ITER:METRES,..."},
                           {"--profile-axis", "profile_axis = columns|rows"},
                           {"--no-artefacts", "artefacts = false"}});
  removed["--cached"] = "--cached: " + std::string(kSearchCachedRemoved);
  removed["--uncached"] = "--uncached: " + std::string(kSearchCachedRemoved);
  removed["--refine"] = "--refine: " + std::string(kRefineRemoved);
  return removed;
}

const std::map<std::string, std::string>&
removedSettingKeys()
{
  static const std::map<std::string, std::string> removed{{"refine", std::string("refine: ") + kRefineRemoved}};
  return removed;
}

const char*
searchModeName(IcpSearchMode mode)
{
  return mode == IcpSearchMode::Exact ? "exact" : "approximate";
}

IcpSearchMode
searchModeOf(const std::string& value)
{
  return value == "exact" ? IcpSearchMode::Exact : IcpSearchMode::Approximate; // checked when read
}

void
checkPaperConflicts(const Settings& settings)
{
  if (!settings.boolean("paper", false))
    return;
  const std::string paper = "the paper preset (" + settings.quote("paper") + ")";
  if (settings.text("metric", "point-to-point") != "point-to-point")
    throw UsageError(settings.quote("metric") + ": " + paper + " is point to point");
  if (settings.text("search", "approximate") != "approximate")
    throw UsageError(settings.quote("search") + ": " + paper + " fixes the search (approximate)");
}
} // namespace pcl_semantic
