#include "jolt/config/yaml_archive.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace jolt::config {
namespace {

std::string numberText(double value) {
  std::ostringstream text;
  text << value;
  return text.str();
}

std::string rangeText(const FieldSpec& spec) {
  const bool has_min = std::isfinite(spec.min), has_max = std::isfinite(spec.max);
  if (has_min && has_max) {
    return "a number in [" + numberText(spec.min) + ", " + numberText(spec.max) + "]";
  }
  if (has_min) return "a number >= " + numberText(spec.min);
  if (has_max) return "a number <= " + numberText(spec.max);
  return "a finite number";
}

std::string joined(const std::vector<std::string>& words) {
  std::string text;
  for (const std::string& word : words) text += (text.empty() ? "" : ", ") + word;
  return text;
}

// The scalar text of a node for messages.
std::string scalarOf(const Node& node) {
  return node.yaml().IsScalar() ? node.yaml().Scalar() : describe(node.yaml());
}

}  // namespace

YamlReader::YamlReader(Node node, Dimensions dimensions)
    : node_(std::move(node)), dimensions_(dimensions) {
  if (node_.isDefined() && !node_.isMap()) {
    node_.fail("expected a map, got " + describe(node_.yaml()));
  }
}

void YamlReader::checkUnknownKeys(const std::vector<std::string>& extra) const {
  if (!node_.isDefined()) return;
  for (const std::string& key : node_.keys()) {
    const bool known = std::find(visited_.begin(), visited_.end(), key) != visited_.end() ||
                       std::find(extra.begin(), extra.end(), key) != extra.end();
    if (known) continue;
    std::vector<std::string> allowed = visited_;
    allowed.insert(allowed.end(), extra.begin(), extra.end());
    node_.fail("unknown key '" + key + "' (allowed: " + joined(allowed) + ")");
  }
}

Node YamlReader::child(const char* name, const FieldSpec& spec) {
  declare(name);
  const Node result = node_[name];
  if (!result.isDefined() && spec.is_required) {
    // The keys present, so a typo of the missing one shows.
    const std::vector<std::string> present = node_.keys();
    node_.fail(std::string("missing required key '") + name + "'" +
               (present.empty() ? std::string() : " (given: " + joined(present) + ")"));
  }
  return result;
}

void YamlReader::declare(const char* name) {
  if (std::find(visited_.begin(), visited_.end(), name) == visited_.end()) {
    visited_.emplace_back(name);
  }
}

bool YamlReader::present(const char* name) const { return node_.has(name); }

void YamlReader::fail(const char* name, const std::string& what) const { node_[name].fail(what); }

void YamlReader::checkNumber(const Node& where, double value, const FieldSpec& spec) const {
  if (!std::isfinite(value) || value < spec.min || value > spec.max) {
    where.fail("expected " + rangeText(spec) + ", got '" + scalarOf(where) + "'");
  }
}

void YamlReader::visitNumber(const char* name, double* value, const FieldSpec& spec) {
  const Node node = child(name, spec);
  if (!node.isDefined()) return;
  const double parsed = node.as<double>();
  checkNumber(node, parsed, spec);
  *value = parsed;
}

void YamlReader::visitInteger(const char* name, int64_t* value, const FieldSpec& spec) {
  const Node node = child(name, spec);
  if (!node.isDefined()) return;
  const int64_t parsed = node.as<int64_t>();
  checkNumber(node, static_cast<double>(parsed), spec);
  *value = parsed;
}

void YamlReader::visitBool(const char* name, bool* value, const FieldSpec& spec) {
  const Node node = child(name, spec);
  if (!node.isDefined()) return;
  *value = node.as<bool>();
}

void YamlReader::visitString(const char* name, std::string* value, const FieldSpec& spec) {
  const Node node = child(name, spec);
  if (!node.isDefined()) return;
  const std::string parsed = node.as<std::string>();
  if (spec.is_non_empty && parsed.empty()) node.fail("expected a non-empty string");
  if (!spec.choices.empty() &&
      std::find(spec.choices.begin(), spec.choices.end(), parsed) == spec.choices.end()) {
    node.fail("expected one of {" + joined(spec.choices) + "}, got '" + parsed + "'");
  }
  *value = parsed;
}

void YamlReader::visitNumbers(const char* name, Eigen::VectorXd* value, int fixed_size,
                              const FieldSpec& spec) {
  const Node node = child(name, spec);
  if (!node.isDefined()) return;
  int size = fixed_size >= 0 ? fixed_size : spec.size;
  if (size < 0 && spec.dim != Dim::kNone) size = dimensions_.of(spec.dim);
  Eigen::VectorXd parsed;
  if (!node.isSequence()) {
    if (!spec.broadcasts || size < 0) {
      node.fail("expected a list of " + (size >= 0 ? std::to_string(size) + " " : std::string()) +
                "numbers, got " + describe(node.yaml()));
    }
    const double number = node.as<double>();
    checkNumber(node, number, spec);
    parsed = Eigen::VectorXd::Constant(size, number);
  } else {
    if (size >= 0 && static_cast<int>(node.size()) != size) {
      node.fail("expected " + std::to_string(size) + " numbers, got " +
                std::to_string(node.size()));
    }
    parsed.resize(static_cast<Eigen::Index>(node.size()));
    for (size_t i = 0; i < node.size(); ++i) {
      const Node element = node[i];
      const double number = element.as<double>();
      checkNumber(element, number, spec);
      parsed[static_cast<Eigen::Index>(i)] = number;
    }
  }
  if (spec.is_non_empty && parsed.size() == 0) node.fail("expected a non-empty list");
  if (spec.is_unit) {
    if (parsed.size() != 3 || !(parsed.norm() > kMinimumUnitNorm)) node.fail("zero normal");
    parsed.normalize();
  }
  *value = parsed;
}

void YamlReader::visitStrings(const char* name, std::vector<std::string>* value,
                              const FieldSpec& spec) {
  const Node node = child(name, spec);
  if (!node.isDefined()) return;
  if (!node.isSequence()) node.fail("expected a list of strings, got " + describe(node.yaml()));
  std::vector<std::string> parsed;
  for (size_t i = 0; i < node.size(); ++i) {
    parsed.push_back(node[i].as<std::string>());
    if (!spec.choices.empty() &&
        std::find(spec.choices.begin(), spec.choices.end(), parsed.back()) == spec.choices.end()) {
      node[i].fail("expected one of {" + joined(spec.choices) + "}, got '" + parsed.back() + "'");
    }
  }
  if (spec.is_non_empty && parsed.empty()) node.fail("expected a non-empty list");
  *value = std::move(parsed);
}

void YamlReader::visitStringMap(const char* name, std::map<std::string, std::string>* map,
                                const FieldSpec& spec) {
  const Node node = child(name, spec);
  if (!node.isDefined()) return;
  if (!node.isMap()) node.fail("expected a map {NAME: value}, got " + describe(node.yaml()));
  std::map<std::string, std::string> parsed;
  for (const std::string& key : node.keys()) {
    const Node value = node[key];
    if (!value.yaml().IsScalar()) value.fail("expected a string, got " + describe(value.yaml()));
    const std::string text = value.as<std::string>();
    if (spec.is_non_empty && text.empty()) value.fail("expected a non-empty string");
    if (!spec.choices.empty() &&
        std::find(spec.choices.begin(), spec.choices.end(), text) == spec.choices.end()) {
      value.fail("expected one of {" + joined(spec.choices) + "}, got '" + text + "'");
    }
    parsed[key] = text;
  }
  *map = std::move(parsed);
}

void YamlReader::visitStruct(const char* name, const FieldSpec& spec,
                             const std::function<void(Archive&)>& fields) {
  const Node node = child(name, spec);
  YamlReader reader(node, dimensions_);
  fields(reader);
  reader.checkUnknownKeys();
}

void YamlReader::visitList(const char* name, const FieldSpec& spec, size_t /*count*/,
                           const std::function<void(size_t)>& resize,
                           const std::function<void(size_t, Archive&)>& element) {
  const Node node = child(name, spec);
  if (!node.isDefined()) return;
  if (!node.isSequence()) node.fail("expected a list, got " + describe(node.yaml()));
  if (spec.is_non_empty && node.size() == 0) node.fail("expected a non-empty list");
  resize(node.size());
  for (size_t i = 0; i < node.size(); ++i) {
    YamlReader reader(node[i], dimensions_);
    element(i, reader);
    reader.checkUnknownKeys();
  }
}

void YamlReader::visitMap(const char* name, const FieldSpec& spec,
                          const std::function<void(const std::vector<std::string>&)>& resize,
                          const std::function<void(size_t, Archive&)>& element) {
  const Node node = child(name, spec);
  if (!node.isDefined()) return;
  if (!node.isMap()) node.fail("expected a map of name -> settings, got " + describe(node.yaml()));
  const std::vector<std::string> keys = node.keys();
  if (spec.is_non_empty && keys.empty()) node.fail("expected a non-empty map");
  resize(keys);
  for (size_t i = 0; i < keys.size(); ++i) {
    YamlReader reader(node[keys[i]], dimensions_);
    element(i, reader);
    reader.checkUnknownKeys();
  }
}

void YamlReader::visitPairs(const char* name,
                            std::vector<std::pair<std::string, std::string>>* pairs,
                            const FieldSpec& spec) {
  const Node node = child(name, spec);
  if (!node.isDefined()) return;
  if (!node.isSequence()) node.fail("expected a list of [name, name] pairs");
  std::vector<std::pair<std::string, std::string>> parsed;
  for (size_t i = 0; i < node.size(); ++i) {
    const Node pair = node[i];
    if (!pair.isSequence() || pair.size() != 2) pair.fail("expected a [name, name] pair");
    parsed.emplace_back(pair[size_t{0}].as<std::string>(), pair[size_t{1}].as<std::string>());
  }
  *pairs = std::move(parsed);
}

}  // namespace jolt::config
