// YAML configuration access that names the bad key and value on every error.
//
//   jolt::config::Node root = jolt::config::loadFile("configs/demo.yaml");
//   const ControllerConfig c = jolt::config::load<ControllerConfig>(root["controller"]);
//
// Sections are read into typed structs by the one loader (config::load, yaml_archive.h; keys,
// ranges and defaults declared once in the struct's Serialize: docs/config.md). Node is the
// document and its locations: lookups, the scalar `type:` a loader dispatches on, and fail().
//
// Every error is a ConfigError whose message holds the file, the key path and the value, e.g.
//   configs/demo.yaml: controller.rate_hz: expected a number > 0, got '-5'
//
// Fragments (loadFile): any map may say `include: file.yaml` (or a list of files); the included
// files' maps are merged under it (two includes giving one key different values is an error
// naming both files), then the map's own keys override what was included. Included files are
// found next to the including file, then in $JOLT_CONFIG_DIR, then in the source tree's
// configs/. A top-level `robot: <name>` is short for `robot: {include: robots/<name>.yaml}`
// (a robot profile: configs/robots/). Errors name the file a value came from.
#pragma once

#include <yaml-cpp/yaml.h>

#include <initializer_list>
#include <limits>
#include <map>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

namespace jolt::config {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Which file each included subtree came from: key path -> file (loadFile with `include:`).
using Provenance = std::map<std::string, std::string>;

class Node {
 public:
  Node() = default;
  Node(YAML::Node node, std::string source, std::string path,
       std::shared_ptr<const Provenance> provenance = nullptr)
      : node_(std::move(node)),
        source_(std::move(source)),
        path_(std::move(path)),
        provenance_(std::move(provenance)) {}
  Node(const Node&) = default;
  Node(Node&&) = default;
  // Rebinds this Node to `other`'s value. YAML::Node's own assignment writes the value into the
  // node it refers to (which would change the document), and its reset() refuses a missing
  // key's node, so the member is re-created from `other`'s.
  Node& operator=(const Node& other) {
    if (this == &other) return *this;
    node_.~Node();
    new (&node_) YAML::Node(other.node_);
    source_ = other.source_;
    path_ = other.path_;
    provenance_ = other.provenance_;
    return *this;
  }
  Node& operator=(Node&& other) { return *this = static_cast<const Node&>(other); }

  bool has(const std::string& key) const;
  // Safe on an undefined node (a missing key): false / 0.
  bool isMap() const { return isDefined() && node_.IsMap(); }
  bool isSequence() const { return isDefined() && node_.IsSequence(); }
  bool isDefined() const { return node_.IsDefined() && !node_.IsNull(); }
  size_t size() const { return isDefined() ? node_.size() : 0; }
  const std::string& path() const { return path_; }
  // The file this node's value came from (the including file, or the fragment it was merged from).
  std::string source() const;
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

  // A sequence of numbers with an exact size (size < 0: any size).
  std::vector<double> getVector(const std::string& key, int size = -1) const;
  std::vector<std::string> getStrings(const std::string& key) const;

  // Error with this node's location: "<source>: <path>: <what>".
  [[noreturn]] void fail(const std::string& what) const;

 private:
  std::string childPath(const std::string& key) const;

  YAML::Node node_;
  std::string source_;
  std::string path_;
  std::shared_ptr<const Provenance> provenance_;
};

// Parses a YAML file and its fragments (`include:`, `robot: <name>`); syntax errors become
// ConfigError with file, line and column.
Node loadFile(const std::string& file);
// The document of `loadFile(file)` with every fragment merged in (a self-contained snapshot).
YAML::Node resolvedFile(const std::string& file);
// Parses YAML text with the same fragment resolution (relative to `source`'s folder).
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
