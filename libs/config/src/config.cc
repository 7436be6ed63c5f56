#include "jolt/config/config.h"

#include <cmath>
#include <cstdlib>
#include <sstream>

namespace jolt::config {

std::string describe(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "nothing";
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  if (node.IsSequence()) return "a list of " + std::to_string(node.size());
  if (node.IsMap()) return "a map";
  return "an unknown node";
}

void Node::fail(const std::string& what) const {
  throw ConfigError(source_ + ": " + (path_.empty() ? std::string("<root>") : path_) + ": " + what);
}

std::string Node::childPath(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

bool Node::has(const std::string& key) const {
  return node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull();
}

Node Node::operator[](const std::string& key) const {
  if (isDefined() && !node_.IsMap()) fail("expected a map, got " + describe(node_));
  if (!isDefined()) return Node(YAML::Node(YAML::NodeType::Undefined), source_, childPath(key));
  return Node(node_[key], source_, childPath(key));
}

Node Node::operator[](size_t index) const {
  if (!node_.IsSequence()) fail("expected a list, got " + describe(node_));
  if (index >= node_.size()) {
    fail("index " + std::to_string(index) + " out of range (size " + std::to_string(node_.size()) +
         ")");
  }
  return Node(node_[index], source_, path_ + "[" + std::to_string(index) + "]");
}

std::vector<std::string> Node::keys() const {
  std::vector<std::string> result;
  if (!node_.IsMap()) return result;
  for (const auto& entry : node_) result.push_back(entry.first.as<std::string>());
  return result;
}

namespace {
bool inRange(double value, double lo, double hi) {
  return std::isfinite(value) && value >= lo && value <= hi;
}
std::string rangeText(double lo, double hi) {
  std::ostringstream text;
  text << "a number in [" << lo << ", " << hi << "]";
  return text.str();
}
}  // namespace

double Node::getInRange(const std::string& key, double lo, double hi) const {
  const Node child = (*this)[key];
  const double value = get<double>(key);
  if (!inRange(value, lo, hi)) {
    child.fail("expected " + rangeText(lo, hi) + ", got '" + child.yaml().Scalar() + "'");
  }
  return value;
}

double Node::getInRange(const std::string& key, double lo, double hi, double fallback) const {
  if (!has(key)) return fallback;
  return getInRange(key, lo, hi);
}

std::vector<double> Node::getVector(const std::string& key, int size) const {
  const Node child = (*this)[key];
  if (!child.isDefined()) fail("missing required key '" + key + "'");
  if (!child.isSequence()) child.fail("expected a list of numbers, got " + describe(child.yaml()));
  if (size >= 0 && static_cast<int>(child.size()) != size) {
    child.fail("expected " + std::to_string(size) + " numbers, got " +
               std::to_string(child.size()));
  }
  std::vector<double> values;
  values.reserve(child.size());
  for (size_t i = 0; i < child.size(); ++i) {
    const double value = child[i].as<double>();
    if (!std::isfinite(value))
      child[i].fail("expected a finite number, got '" + child[i].yaml().Scalar() + "'");
    values.push_back(value);
  }
  return values;
}

std::vector<std::string> Node::getStrings(const std::string& key) const {
  const Node child = (*this)[key];
  if (!child.isDefined()) fail("missing required key '" + key + "'");
  if (!child.isSequence()) child.fail("expected a list of strings, got " + describe(child.yaml()));
  std::vector<std::string> values;
  for (size_t i = 0; i < child.size(); ++i) values.push_back(child[i].as<std::string>());
  return values;
}

std::string Node::getChoice(const std::string& key,
                            std::initializer_list<const char*> allowed) const {
  const std::string value = get<std::string>(key);
  std::string options;
  for (const char* option : allowed) {
    if (value == option) return value;
    options += (options.empty() ? "" : ", ") + std::string(option);
  }
  (*this)[key].fail("expected one of {" + options + "}, got '" + value + "'");
}

std::string Node::getChoice(const std::string& key, std::initializer_list<const char*> allowed,
                            const std::string& fallback) const {
  if (!has(key)) return fallback;
  return getChoice(key, allowed);
}

void Node::checkKeys(std::initializer_list<const char*> allowed) const {
  if (!isDefined()) return;
  if (!node_.IsMap()) fail("expected a map, got " + describe(node_));
  for (const auto& entry : node_) {
    const std::string key = entry.first.as<std::string>();
    bool known = false;
    std::string options;
    for (const char* option : allowed) {
      known = known || key == option;
      options += (options.empty() ? "" : ", ") + std::string(option);
    }
    if (!known) fail("unknown key '" + key + "' (allowed: " + options + ")");
  }
}

std::string resolveAssetPath(const std::string& path) {
  if (path.empty() || path.front() == '/') return path;
  const char* env = std::getenv("JOLT_ASSETS_DIR");
  const std::string dir = (env != nullptr && env[0] != '\0') ? env : JOLT_DEFAULT_ASSETS_DIR;
  return dir + "/" + path;
}

Node loadFile(const std::string& file) {
  try {
    return Node(YAML::LoadFile(file), file, "");
  } catch (const YAML::BadFile&) {
    throw ConfigError(file + ": cannot open config file");
  } catch (const YAML::ParserException& error) {
    throw ConfigError(file + ": YAML syntax error at line " + std::to_string(error.mark.line + 1) +
                      ", column " + std::to_string(error.mark.column + 1) + ": " + error.msg);
  }
}

Node loadString(const std::string& text, const std::string& source) {
  try {
    return Node(YAML::Load(text), source, "");
  } catch (const YAML::ParserException& error) {
    throw ConfigError(source + ": YAML syntax error at line " +
                      std::to_string(error.mark.line + 1) + ", column " +
                      std::to_string(error.mark.column + 1) + ": " + error.msg);
  }
}

}  // namespace jolt::config
