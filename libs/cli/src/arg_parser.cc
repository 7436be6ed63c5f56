#include "jolt/cli/arg_parser.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace jolt::cli {
namespace {

constexpr size_t kHelpColumn = 26;  // where the help text of an option starts in the usage

std::string formatNumber(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

std::string describe(const Range& range) {
  const bool has_min = std::isfinite(range.min);
  const bool has_max = std::isfinite(range.max);
  if (has_min && has_max) {
    return std::string(range.min_exclusive ? "(" : "[") + formatNumber(range.min) + ", " +
           formatNumber(range.max) + "]";
  }
  if (has_min) return (range.min_exclusive ? "> " : ">= ") + formatNumber(range.min);
  if (has_max) return "<= " + formatNumber(range.max);
  return "";
}

double parseNumber(const std::string& name, const std::string& text, const Range& range,
                   bool integer) {
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  const bool parsed = !text.empty() && end != nullptr && *end == '\0' && std::isfinite(value);
  const char* kind = integer ? "an integer" : "a number";
  const std::string within = describe(range);
  const std::string expected =
      std::string("expected ") + kind + (within.empty() ? "" : " " + within);
  if (!parsed || (integer && value != std::floor(value))) {
    throw UsageError(name + ": " + expected + ", got '" + text + "'");
  }
  const bool below = range.min_exclusive ? !(value > range.min) : !(value >= range.min);
  if (below || !(value <= range.max)) {
    throw UsageError(name + ": " + expected + ", got '" + text + "'");
  }
  return value;
}

}  // namespace

ArgParser::ArgParser(std::string program, std::string summary)
    : program_(std::move(program)), summary_(std::move(summary)) {}

ArgParser& ArgParser::add(Option option) {
  if (find(option.name) != nullptr) {
    throw std::logic_error(program_ + ": option " + option.name + " declared twice");
  }
  options_.push_back(std::move(option));
  return *this;
}

ArgParser::Option* ArgParser::find(const std::string& name) {
  for (Option& option : options_) {
    if (option.name == name) return &option;
  }
  return nullptr;
}

ArgParser& ArgParser::flag(const std::string& name, bool* value, const std::string& help) {
  return add({name, "", help, "", false, false, [value](const std::string&) { *value = true; }});
}

ArgParser& ArgParser::flagSetting(const std::string& name, std::string* target,
                                  const std::string& setting, const std::string& help) {
  return add({name, "", help, "", false, false,
              [target, setting](const std::string&) { *target = setting; }});
}

ArgParser& ArgParser::option(const std::string& name, std::string* value,
                             const std::string& metavar, const std::string& help) {
  return add({name, metavar, help, *value, false, false,
              [value](const std::string& text) { *value = text; }});
}

ArgParser& ArgParser::option(const std::string& name, double* value, const std::string& metavar,
                             const std::string& help, Range range) {
  std::string text = describe(range);
  return add({name, metavar, help + (text.empty() ? "" : " (" + text + ")"), formatNumber(*value),
              false, false, [name, value, range](const std::string& word) {
                *value = parseNumber(name, word, range, false);
              }});
}

ArgParser& ArgParser::option(const std::string& name, int* value, const std::string& metavar,
                             const std::string& help, Range range) {
  // An int option never takes a value outside int's range.
  range.min = std::max(range.min, static_cast<double>(std::numeric_limits<int>::min()));
  range.max = std::min(range.max, static_cast<double>(std::numeric_limits<int>::max()));
  std::string text = describe(range);
  if (range.min <= std::numeric_limits<int>::min() &&
      range.max >= std::numeric_limits<int>::max()) {
    text.clear();
  }
  return add({name, metavar, help + (text.empty() ? "" : " (" + text + ")"), std::to_string(*value),
              false, false, [name, value, range](const std::string& word) {
                *value = static_cast<int>(parseNumber(name, word, range, true));
              }});
}

ArgParser& ArgParser::repeated(const std::string& name, std::vector<std::string>* values,
                               const std::string& metavar, const std::string& help) {
  return add({name, metavar, help + " (repeatable)", "", false, false,
              [values](const std::string& text) { values->push_back(text); }});
}

ArgParser& ArgParser::positional(const std::string& metavar, std::string* value,
                                 const std::string& help, bool required) {
  positionals_.push_back({metavar, help, required, value});
  return *this;
}

ArgParser& ArgParser::rest(const std::string& metavar, std::vector<std::string>* values,
                           const std::string& help) {
  rest_metavar_ = metavar;
  rest_help_ = help;
  rest_ = values;
  return *this;
}

ArgParser& ArgParser::required() {
  if (options_.empty()) throw std::logic_error(program_ + ": required() before any option");
  options_.back().required = true;
  return *this;
}

ArgParser& ArgParser::exclusive(std::vector<std::string> names) {
  for (const std::string& name : names) {
    if (find(name) == nullptr) {
      throw std::logic_error(program_ + ": exclusive group names undeclared option " + name);
    }
  }
  exclusive_groups_.push_back(std::move(names));
  return *this;
}

ArgParser& ArgParser::epilog(std::string text) {
  epilog_ = std::move(text);
  return *this;
}

void ArgParser::parse(int argc, const char* const* argv) {
  parse(std::vector<std::string>(argv + (argc > 0 ? 1 : 0), argv + argc));
}

void ArgParser::parse(const std::vector<std::string>& words) {
  help_requested_ = false;
  positionals_filled_ = 0;
  for (Option& option : options_) option.given = false;
  bool options_ended = false;
  for (size_t i = 0; i < words.size(); ++i) {
    const std::string& word = words[i];
    const bool is_option = !options_ended && word.size() > 1 && word[0] == '-';
    if (!is_option) {
      if (positionals_filled_ < positionals_.size()) {
        *positionals_[positionals_filled_++].value = word;
      } else if (rest_ != nullptr) {
        rest_->push_back(word);
      } else {
        throw UsageError("unexpected argument '" + word + "'");
      }
      continue;
    }
    if (word == "--") {
      options_ended = true;
      continue;
    }
    if (word == "-h" || word == "--help") {
      help_requested_ = true;
      return;
    }
    const size_t equals = word.find('=');
    const std::string name = word.substr(0, equals);
    Option* option = find(name);
    if (option == nullptr) throw UsageError("unknown option '" + name + "'");
    std::string value;
    if (option->metavar.empty()) {
      if (equals != std::string::npos)
        throw UsageError(name + " takes no value, got '" + word + "'");
    } else if (equals != std::string::npos) {
      value = word.substr(equals + 1);
    } else if (i + 1 < words.size()) {
      value = words[++i];
    } else {
      throw UsageError(name + " needs a value (" + option->metavar + ")");
    }
    option->apply(value);
    option->given = true;
  }
  checkAfterParse();
}

void ArgParser::checkAfterParse() const {
  for (const Option& option : options_) {
    if (option.required && !option.given) throw UsageError(option.name + " is required");
  }
  for (size_t i = positionals_filled_; i < positionals_.size(); ++i) {
    if (positionals_[i].required) throw UsageError("missing " + positionals_[i].metavar);
  }
  for (const std::vector<std::string>& group : exclusive_groups_) {
    std::string first;
    for (const std::string& name : group) {
      const auto it = std::find_if(options_.begin(), options_.end(),
                                   [&](const Option& o) { return o.name == name; });
      if (!it->given) continue;
      if (!first.empty()) throw UsageError("give only one of " + first + " and " + name);
      first = name;
    }
  }
}

bool ArgParser::given(const std::string& name) const {
  for (const Option& option : options_) {
    if (option.name == name) return option.given;
  }
  throw std::logic_error(program_ + ": given() of undeclared option " + name);
}

std::string ArgParser::usage() const {
  std::ostringstream out;
  out << "usage: " << program_;
  for (const Option& option : options_) {
    const std::string text = option.name + (option.metavar.empty() ? "" : " " + option.metavar);
    out << (option.required ? " " + text : " [" + text + "]");
  }
  for (const Positional& positional : positionals_) {
    out << (positional.required ? " " + positional.metavar : " [" + positional.metavar + "]");
  }
  if (rest_ != nullptr) out << " [" << rest_metavar_ << "...]";
  out << "\n";
  if (!summary_.empty()) out << "  " << summary_ << "\n";
  auto line = [&out](const std::string& left, const std::string& help) {
    out << "  " << left;
    if (left.size() + 2 < kHelpColumn) {
      out << std::string(kHelpColumn - left.size() - 2, ' ');
    } else {
      out << "\n" << std::string(kHelpColumn, ' ');
    }
    out << help << "\n";
  };
  for (const Positional& positional : positionals_) line(positional.metavar, positional.help);
  if (rest_ != nullptr) line(rest_metavar_ + "...", rest_help_);
  for (const Option& option : options_) {
    const bool show_default = !option.metavar.empty() && !option.default_text.empty();
    line(option.name + (option.metavar.empty() ? "" : " " + option.metavar),
         option.help + (show_default ? " [default: " + option.default_text + "]" : ""));
  }
  line("-h, --help", "print this help and exit");
  if (!epilog_.empty()) out << epilog_ << (epilog_.back() == '\n' ? "" : "\n");
  return out.str();
}

int ArgParser::parseOrExitCode(int argc, const char* const* argv) {
  try {
    parse(argc, argv);
  } catch (const UsageError& error) {
    std::fprintf(stderr, "%s: %s\n%s", program_.c_str(), error.what(), usage().c_str());
    return kExitUsageError;
  }
  if (help_requested_) {
    std::fputs(usage().c_str(), stdout);
    return 0;
  }
  return -1;
}

}  // namespace jolt::cli
