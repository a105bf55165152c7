#include <tool_support/command_line.h>

#include <pcl/console/print.h>

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>

namespace pcl_semantic
{
CommandLine::CommandLine(int argc, const char* const* argv, const std::set<std::string>& switches,
                         const std::set<std::string>& options, const std::map<std::string, std::string>& removed)
{
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (const auto gone = removed.find(arg); gone != removed.end())
      throw UsageError(gone->second);
    if (arg == "--help" || arg == "-h")
      help_ = true;
    else if (switches.count(arg))
      switches_given_.insert(arg);
    else if (options.count(arg)) {
      if (i + 1 >= argc)
        throw UsageError(arg + " needs a value");
      values_[arg] = argv[++i];
    }
    else if (arg.size() > 1 && arg[0] == '-' && !(std::isdigit(static_cast<unsigned char>(arg[1])) || arg[1] == '.'))
      throw UsageError("unknown flag " + arg);
    else
      positional_.push_back(arg);
  }
}

bool
CommandLine::has(const std::string& flag) const
{
  return switches_given_.count(flag) || values_.count(flag);
}

std::string
CommandLine::get(const std::string& option, const std::string& fallback) const
{
  const auto it = values_.find(option);
  return it == values_.end() ? fallback : it->second;
}

double
CommandLine::getNumber(const std::string& option, double fallback, double min, double max) const
{
  const auto it = values_.find(option);
  if (it == values_.end())
    return fallback;
  char* end = nullptr;
  const double v = std::strtod(it->second.c_str(), &end);
  if (end == it->second.c_str() || *end != '\0' || !std::isfinite(v))
    throw UsageError(option + " expects a number, got '" + it->second + "'");
  if (v < min || v > max)
    throw UsageError(option + " must lie in [" + std::to_string(min) + ", " + std::to_string(max) +
                     "], got " + it->second);
  return v;
}

int
CommandLine::getInteger(const std::string& option, int fallback, int min, int max) const
{
  const double v = getNumber(option, fallback, min, max);
  if (v != std::floor(v))
    throw UsageError(option + " expects a whole number, got '" + get(option, "") + "'");
  return static_cast<int>(v);
}

void
CommandLine::requirePositional(std::size_t min, std::size_t max) const
{
  if (positional_.size() < min)
    throw UsageError("missing argument(s)");
  if (positional_.size() > max)
    throw UsageError("unexpected argument '" + positional_[max] + "'");
}

std::vector<std::pair<int, double>>
parseDistanceSchedule(const std::string& flag, const std::string& text)
{
  std::vector<std::pair<int, double>> steps;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = std::min(text.find(',', start), text.size());
    const std::string item = text.substr(start, end - start);
    const std::size_t colon = item.find(':');
    char* stop_i = nullptr;
    char* stop_d = nullptr;
    if (colon == std::string::npos)
      throw UsageError(flag + ": expected ITER:METRES, got '" + item + "'");
    const std::string first = item.substr(0, colon), second = item.substr(colon + 1);
    const long iteration = std::strtol(first.c_str(), &stop_i, 10);
    const double metres = std::strtod(second.c_str(), &stop_d);
    if (first.empty() || second.empty() || *stop_i != '\0' || *stop_d != '\0' || iteration < 0 ||
        !(metres > 0) || !std::isfinite(metres))
      throw UsageError(flag + ": expected ITER:METRES with ITER >= 0 and METRES > 0, got '" + item + "'");
    steps.emplace_back(static_cast<int>(iteration), metres);
    start = end + 1;
  }
  return steps;
}

std::array<double, 3>
parseVector3(const std::string& flag, const std::string& text, const std::string& expected)
{
  std::stringstream in(text);
  std::array<double, 3> v{};
  char comma1 = 0, comma2 = 0;
  std::string rest;
  if (!(in >> v[0] >> comma1 >> v[1] >> comma2 >> v[2]) || comma1 != ',' || comma2 != ',' || (in >> rest) ||
      !std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]))
    throw UsageError(flag + " expects " + expected + ", got '" + text + "'");
  return v;
}

std::array<double, 6>
parseRobotBox(const std::string& flag, const std::string& text)
{
  std::array<double, 6> box{};
  std::size_t start = 0;
  for (int k = 0; k < 6; ++k) {
    const std::size_t end = k < 5 ? text.find(',', start) : text.size();
    if (end == std::string::npos)
      throw UsageError(flag + " expects six numbers XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX, got '" + text + "'");
    const std::string item = text.substr(start, end - start);
    char* stop = nullptr;
    box[k] = std::strtod(item.c_str(), &stop);
    if (item.empty() || *stop != '\0' || !std::isfinite(box[k]))
      throw UsageError(flag + " expects six finite numbers XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX, got '" + text + "'");
    start = end + 1;
  }
  const char* axis[] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k)
    if (!(box[k] < box[k + 3]))
      throw UsageError(flag + ": " + axis[k] + "min must be less than " + axis[k] + "max, got '" + text + "'");
  return box;
}

int
runTool(const char* tool, const char* usage, int (*body)(const CommandLine&), int argc,
        const char* const* argv, const std::set<std::string>& switches,
        const std::set<std::string>& options, const std::map<std::string, std::string>& removed)
{
  // The tools report every problem in one line of their own; PCL's console messages would
  // only repeat it over several.
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  try {
    const CommandLine cl(argc, argv, switches, options, removed);
    if (cl.helpRequested()) {
      std::cout << usage;
      return 0;
    }
    return body(cl);
  }
  catch (const UsageError& e) {
    std::cerr << tool << ": " << e.what() << "\n" << usage;
    return 2;
  }
  catch (const std::exception& e) {
    std::cerr << tool << ": error: " << e.what() << "\n";
    return 1;
  }
}
} // namespace pcl_semantic
