// YAML configuration access that names the bad key and value on every error.
//
//   jolt::config::Node root = jolt::config::loadFile("configs/demo.yaml");
//   const double rate = root["controller"].get<double>("rate_hz", 1000.0);
//   root["controller"].checkKeys({"rate_hz", "gains"});   // rejects typos
//
// Every error is a ConfigError whose message holds the file, the key path and the value, e.g.
//   configs/demo.yaml: controller.rate_hz: expected a number > 0, got '-5'
#pragma once

#include <yaml-cpp/yaml.h>

#include <initializer_list>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace jolt::config {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Node {
 public:
  Node() = default;
  Node(YAML::Node node, std::string source, std::string path)
      : node_(std::move(node)), source_(std::move(source)), path_(std::move(path)) {}

  bool has(const std::string& key) const;
  bool isMap() const { return node_.IsMap(); }
  bool isSequence() const { return node_.IsSequence(); }
  bool isDefined() const { return node_.IsDefined() && !node_.IsNull(); }
  size_t size() const { return node_.size(); }
  const std::string& path() const { return path_; }
  const std::string& source() const { return source_; }
  const YAML::Node& yaml() const { return node_; }

  // Child by key; a missing child is an undefined Node (get() on it throws naming the path).
  Node operator[](const std::string& key) const;
  // Sequence element.
  Node operator[](size_t index) const;
  // Map keys, in file order.
  std::vector<std::string> keys() const;

  // Required scalar child.
  template <class T>
  T get(const std::string& key) const;
  // Optional scalar child.
  template <class T>
  T get(const std::string& key, const T& fallback) const;
  // This node as a scalar.
  template <class T>
  T as() const;

  // Numeric child within [lo, hi] (inclusive).
  double getInRange(const std::string& key, double lo, double hi) const;
  double getInRange(const std::string& key, double lo, double hi, double fallback) const;
  // A sequence of numbers with an exact size (size < 0: any size).
  std::vector<double> getVector(const std::string& key, int size = -1) const;
  std::vector<std::string> getStrings(const std::string& key) const;
  // One of `allowed`.
  std::string getChoice(const std::string& key, std::initializer_list<const char*> allowed) const;
  std::string getChoice(const std::string& key, std::initializer_list<const char*> allowed,
                        const std::string& fallback) const;

  // Throws naming the first key of this map that is not in `allowed` (catches typos).
  void checkKeys(std::initializer_list<const char*> allowed) const;

  // Error with this node's location: "<source>: <path>: <what>".
  [[noreturn]] void fail(const std::string& what) const;

 private:
  std::string childPath(const std::string& key) const;

  YAML::Node node_;
  std::string source_;
  std::string path_;
};

// Parses a YAML file; syntax errors become ConfigError with file, line and column.
Node loadFile(const std::string& file);
Node loadString(const std::string& text, const std::string& source = "<string>");

// Resolves an asset path from a config (URDF, scene): absolute paths stay; relative ones are
// taken in $JOLT_ASSETS_DIR if set, else in the build's assets folder (build/assets).
std::string resolveAssetPath(const std::string& path);

// --- implementation of the templates ---------------------------------------------------------

std::string describe(const YAML::Node& node);

template <class T>
T Node::as() const {
  if (!isDefined()) fail("missing value");
  if (!node_.IsScalar()) fail("expected a scalar, got " + describe(node_));
  try {
    return node_.as<T>();
  } catch (const YAML::Exception&) {
    fail("cannot read '" + node_.Scalar() + "' as the expected type");
  }
}

template <class T>
T Node::get(const std::string& key) const {
  const Node child = (*this)[key];
  if (!child.isDefined()) fail("missing required key '" + key + "'");
  return child.as<T>();
}

template <class T>
T Node::get(const std::string& key, const T& fallback) const {
  const Node child = (*this)[key];
  if (!child.isDefined()) return fallback;
  return child.as<T>();
}

}  // namespace jolt::config
