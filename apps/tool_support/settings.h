#pragma once
/// \file settings.h
/// The tools' settings: each one a key of a settings file (`--config FILE`), some also a flag.
/// One parser for every tool; each tool lists its keys (SettingKey).
///
/// Precedence, lowest first: the tool's defaults < the `--paper` preset (`paper = true`) < the
/// settings file < the flags. A value the settings file or a flag gives is used as given;
/// defaults that follow from another setting (e.g. the metric's d_max schedule) are defaults.
///
/// The settings file format (README, "Settings files"):
///
///     # a comment: from '#' to the end of the line, on a line of its own or after a value
///     metric = point-to-point
///     max_iterations = 80
///
/// One `key = value` a line, spaces around either optional; blank lines are skipped. Keys are
/// the tool's (its --help lists them); booleans are `true` or `false`; numbers as the flags
/// take them. An unknown key, a bad value, a key given twice, a line without `=` or a file
/// that cannot be read is an error naming FILE:LINE, before the tool reads or writes anything.

#include <tool_support/command_line.h>

#include <map>
#include <set>
#include <string>
#include <vector>

namespace pcl_semantic
{
class JsonWriter;
enum class IcpSearchMode; // registration/icp_search_mode.h

/// One setting a tool takes.
struct SettingKey
{
  enum class Type
  {
    Boolean, ///< true | false
    Number,  ///< within [min, max]
    Integer, ///< a whole number within [min, max]
    Choice,  ///< one of `choices`
    Text,    ///< anything `check` accepts
  };
  std::string name;                 ///< the settings file's key, e.g. "max_iterations"
  Type type = Type::Text;
  double min = 0, max = 0;          ///< Number, Integer
  std::vector<std::string> choices; ///< Choice
  /// Text: throws UsageError for a bad value; `subject` ("--flag" or "FILE:LINE: key") starts
  /// its message.
  void (*check)(const std::string& subject, const std::string& value) = nullptr;
  std::string flag;       ///< the flag that sets it too ("" = the settings file only)
  std::string flag_sets;  ///< a switch flag's value ("true" / "false"); "" = the flag takes a value
  bool paper = false;     ///< the --paper preset sets it (report.json says "paper" for its source)
};

/// The settings of one run, as the flags and the settings file (`--config FILE`) give them.
/// Values are checked when read, so a bad one stops the tool before it does anything.
class Settings
{
public:
  /// Reads the settings file `--config` names (if any) and the flags of `cl` for `keys`.
  /// Throws UsageError naming the flag, or FILE:LINE for the file.
  Settings(std::vector<SettingKey> keys, const CommandLine& cl);

  /// Whether the settings file or a flag gives `key` (which must be one of the keys).
  bool given(const std::string& key) const;
  /// The value given (a flag's over the file's), or `fallback`.
  std::string text(const std::string& key, const std::string& fallback) const;
  bool boolean(const std::string& key, bool fallback) const;
  double number(const std::string& key, double fallback) const;
  int integer(const std::string& key, int fallback) const;
  /// Where the value came from, to start a message: "--metric" or "FILE:LINE: metric";
  /// "" when neither gave it.
  std::string where(const std::string& key) const;
  /// The setting as given, for a message: "--metric point-to-plane", "--paper" or
  /// "FILE:LINE: metric = point-to-plane"; "" when neither gave it.
  std::string quote(const std::string& key) const;
  /// Where the value in effect came from: "flag", "config", else "paper" (with the preset on,
  /// for a key it sets) or "default".
  std::string source(const std::string& key, bool paper) const;
  /// The settings file read ("" = none).
  const std::string& file() const { return file_; }
  const std::vector<SettingKey>& keys() const { return keys_; }

  /// Writes "settings": {"config_file" ("" = none), "precedence", "values": {key: value in
  /// effect}, "from": {key: source}}
  /// into an open JSON object; `in_effect` gives each key's value as a config file would.
  void writeJson(JsonWriter& json, const std::map<std::string, std::string>& in_effect, bool paper) const;
  /// The same as lines "  key = value  # source", after a first line naming the file.
  std::string describe(const std::map<std::string, std::string>& in_effect, bool paper) const;

private:
  struct Given
  {
    std::string value, where;
    bool flag = false;
  };
  const SettingKey& key(const std::string& name) const;
  const Given* find(const std::string& name) const;

  std::vector<SettingKey> keys_;
  std::map<std::string, Given> given_;
  std::string file_;
};

/// Checks `value` against `key`'s type; throws UsageError starting with `subject` otherwise.
void checkSettingValue(const SettingKey& key, const std::string& subject, const std::string& value);

/// One settings file: key -> (value, line). Throws UsageError "FILE:LINE: ..." for an unknown
/// key, a bad value, a key given twice or a line that is not `key = value`, and "--config FILE:
/// ..." for a file that cannot be read.
std::map<std::string, std::pair<std::string, int>> readSettingsFile(const std::string& path,
                                                                    const std::vector<SettingKey>& keys);

/// The removed flag's message: "--exact is now the settings file key `search = exact` (--config
/// FILE; see README, Settings files)".
std::string movedToSettingsFile(const std::string& flag, const std::string& key_line);
/// The same for each flag of `flag_to_key_line`: flag -> message, as runTool takes them.
std::map<std::string, std::string> movedToSettingsFile(const std::map<std::string, std::string>& flag_to_key_line);

/// The flags of `keys` with values (options) and without (switches), for CommandLine, with
/// "--config" and the tool's `other_options`.
std::set<std::string> settingSwitches(const std::vector<SettingKey>& keys, std::set<std::string> other_switches);
std::set<std::string> settingOptions(const std::vector<SettingKey>& keys, std::set<std::string> other_options);

/// A number as a settings file gives it back (%g).
std::string settingNumber(double value);
/// A d_max schedule as the `schedule` key takes it: ITER:METRES,...
template <typename Steps>
std::string
scheduleText(const Steps& steps)
{
  std::string text;
  for (const auto& step : steps)
    text += (text.empty() ? "" : ",") + std::to_string(step.first_iteration) + ":" + settingNumber(step.max_distance);
  return text;
}

/// The checks of the Text keys the tools share.
void checkSchedule(const std::string& subject, const std::string& value);  ///< ITER:METRES,...
void checkRobotBox(const std::string& subject, const std::string& value);  ///< six numbers, or "none"
void checkSearch(const std::string& subject, const std::string& value);    ///< approximate | exact

/// The keys pcl_semantic_map and pcl_semantic_register share, in this order: paper (--paper),
/// metric (--metric), semantic (--no-semantic), robot_box (--robot-box), then the settings file
/// only: search, max_iterations, schedule, profile_axis, artefacts.
std::vector<SettingKey> sharedSettingKeys();
/// The flags both tools removed (--exact, --max-iterations, --schedule, --profile-axis,
/// --no-artefacts, moved to the settings file; --cached, --uncached, --refine, gone in 0.5.0):
/// flag -> message.
std::map<std::string, std::string> sharedRemovedFlags();
/// The settings file keys removed from every tool (refine, 0.5.0): key -> message.
const std::map<std::string, std::string>& removedSettingKeys();
/// Why `search = cached` (and --cached, --uncached) and `refine` (and --refine) are gone.
constexpr const char* kSearchCachedRemoved =
    "removed in 0.5.0: the approximate search (search = approximate, the default) always runs "
    "through the cache, which gives the same pairs (CHANGELOG.md)";
constexpr const char* kRefineRemoved =
    "removed in 0.5.0: the exact-search refinement after approximate convergence was measured to "
    "leave the error where it was at 35-63 % more time (CHANGELOG.md)";
/// The `search` key's value for a mode and back: "approximate", "exact".
const char* searchModeName(IcpSearchMode mode);
IcpSearchMode searchModeOf(const std::string& value);
/// Throws UsageError where the settings contradict the paper preset: a metric other than
/// point-to-point, a search other than approximate.
void checkPaperConflicts(const Settings& settings);
} // namespace pcl_semantic
