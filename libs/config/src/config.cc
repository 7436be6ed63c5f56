#include "jolt/config/config.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "jolt/config/robot_composition.h"

namespace jolt::config {

std::string describe(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "nothing";
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  if (node.IsSequence()) return "a list of " + std::to_string(node.size());
  if (node.IsMap()) return "a map";
  return "an unknown node";
}

std::string Node::source() const {
  if (!provenance_) return source_;
  // The longest recorded path that is this path or an ancestor of it.
  for (std::string path = path_;;) {
    const auto it = provenance_->find(path);
    if (it != provenance_->end()) return it->second;
    const size_t cut = path.find_last_of(".[");
    if (cut == std::string::npos || path.empty()) break;
    path.resize(cut);
  }
  return source_;
}

void Node::fail(const std::string& what) const {
  throw ConfigError(source() + ": " + (path_.empty() ? std::string("<root>") : path_) + ": " +
                    what);
}

std::string Node::childPath(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

bool Node::has(const std::string& key) const {
  return isMap() && node_[key].IsDefined() && !node_[key].IsNull();
}

Node Node::operator[](const std::string& key) const {
  if (isDefined() && !node_.IsMap()) fail("expected a map, got " + describe(node_));
  if (!isDefined()) {
    return Node(YAML::Node(YAML::NodeType::Undefined), source_, childPath(key), provenance_);
  }
  return Node(node_[key], source_, childPath(key), provenance_);
}

Node Node::operator[](size_t index) const {
  if (!isSequence()) fail("expected a list, got " + describe(node_));
  if (index >= node_.size()) {
    fail("index " + std::to_string(index) + " out of range (size " + std::to_string(node_.size()) +
         ")");
  }
  return Node(node_[index], source_, path_ + "[" + std::to_string(index) + "]", provenance_);
}

std::vector<std::string> Node::keys() const {
  std::vector<std::string> result;
  if (!isMap()) return result;
  for (const auto& entry : node_) result.push_back(entry.first.as<std::string>());
  return result;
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

std::string resolveAssetPath(const std::string& path) {
  if (path.empty() || path.front() == '/') return path;
  const char* env = std::getenv("JOLT_ASSETS_DIR");
  const std::string dir = (env != nullptr && env[0] != '\0') ? env : JOLT_DEFAULT_ASSETS_DIR;
  return dir + "/" + path;
}

namespace {

constexpr const char* kIncludeKey = "include";
constexpr const char* kRobotKey = "robot";
constexpr const char* kRobotProfileDir = "robots/";
// Guards against a fragment that includes itself through others.
constexpr int kMaxIncludeDepth = 16;

YAML::Node parseFile(const std::string& file) {
  try {
    return YAML::LoadFile(file);
  } catch (const YAML::BadFile&) {
    throw ConfigError(file + ": cannot open config file");
  } catch (const YAML::ParserException& error) {
    throw ConfigError(file + ": YAML syntax error at line " + std::to_string(error.mark.line + 1) +
                      ", column " + std::to_string(error.mark.column + 1) + ": " + error.msg);
  }
}

std::string directoryOf(const std::string& file) {
  const size_t slash = file.find_last_of('/');
  return slash == std::string::npos ? std::string(".") : file.substr(0, slash);
}

bool fileExists(const std::string& path) {
  std::ifstream probe(path);
  return probe.good();
}

// An included file: next to the including file, then $JOLT_CONFIG_DIR, then the source configs/.
std::string findInclude(const std::string& name, const std::string& including_file,
                        const std::string& where) {
  if (!name.empty() && name.front() == '/') {
    if (fileExists(name)) return name;
  } else {
    std::vector<std::string> candidates{directoryOf(including_file) + "/" + name};
    const char* env = std::getenv("JOLT_CONFIG_DIR");
    if (env != nullptr && env[0] != '\0') candidates.push_back(std::string(env) + "/" + name);
    candidates.push_back(std::string(JOLT_DEFAULT_CONFIG_DIR) + "/" + name);
    for (const std::string& candidate : candidates) {
      if (fileExists(candidate)) return candidate;
    }
  }
  throw ConfigError(including_file + ": " + where + ": cannot find included file '" + name +
                    "' (looked next to the file, in $JOLT_CONFIG_DIR and in " +
                    JOLT_DEFAULT_CONFIG_DIR + ")");
}

std::string childPathOf(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

std::string emitted(const YAML::Node& node) {
  YAML::Emitter out;
  out << node;
  return out.c_str();
}

// Resolves the fragments of one document (see config.h).
class FragmentResolver {
 public:
  Provenance provenance;

  YAML::Node resolve(const YAML::Node& node, const std::string& file, const std::string& path,
                     int depth) {
    if (depth > kMaxIncludeDepth) {
      throw ConfigError(file + ": " + path + ": includes nest deeper than " +
                        std::to_string(kMaxIncludeDepth) + " (a cycle?)");
    }
    if (node.IsSequence()) {
      YAML::Node result(YAML::NodeType::Sequence);
      for (size_t i = 0; i < node.size(); ++i) {
        result.push_back(resolve(node[i], file, path + "[" + std::to_string(i) + "]", depth));
      }
      return result;
    }
    if (!node.IsMap()) return node;
    YAML::Node merged(YAML::NodeType::Map);
    std::map<std::string, std::string> origin;  // key -> file it came from, for conflicts
    const YAML::Node includes = node[kIncludeKey];
    if (includes.IsDefined() && !includes.IsNull()) {
      for (const std::string& name : includeNames(includes, file, path)) {
        const std::string where =
            path.empty() ? std::string(kIncludeKey) : path + "." + kIncludeKey;
        const std::string included = findInclude(name, file, where);
        const YAML::Node fragment = resolve(parseFile(included), included, path, depth + 1);
        if (!fragment.IsMap()) {
          throw ConfigError(included + ": an included fragment must be a map");
        }
        mergeFragment(&merged, fragment, included, path, &origin);
      }
    }
    for (const auto& entry : node) {
      const std::string key = entry.first.as<std::string>();
      if (key == kIncludeKey) continue;
      const std::string child_path = childPathOf(path, key);
      YAML::Node value = entry.second;
      if (path.empty() && key == kRobotKey && value.IsScalar()) {
        // `robot: panda`: the profile configs/robots/panda.yaml.
        YAML::Node profile(YAML::NodeType::Map);
        profile[kIncludeKey] = std::string(kRobotProfileDir) + value.Scalar() + ".yaml";
        value = profile;
      }
      // The value's own fragments (a `robot: <name>`, a nested include) record their provenance
      // apart: overlaying it must only forget what this level's fragments said.
      Provenance outer = std::move(provenance);
      provenance.clear();
      YAML::Node resolved = resolve(value, file, child_path, depth);
      Provenance inner = std::move(provenance);
      provenance = std::move(outer);
      if (path.empty() && key == kRobotKey && isComposedProfile(resolved)) {
        // A composed robot profile (robot_composition.h): every reader sees the flat one.
        const Node composite(resolved, file, child_path, std::make_shared<const Provenance>(inner));
        resolved = composeRobotProfile(composite);
      }
      overlay(&merged, key, resolved, file, child_path, origin);
      for (auto& [inner_path, inner_source] : inner) provenance[inner_path] = inner_source;
    }
    return merged;
  }

 private:
  static std::vector<std::string> includeNames(const YAML::Node& includes, const std::string& file,
                                               const std::string& path) {
    std::vector<std::string> names;
    if (includes.IsScalar()) {
      names.push_back(includes.Scalar());
    } else if (includes.IsSequence()) {
      for (const auto& entry : includes) {
        if (!entry.IsScalar()) break;
        names.push_back(entry.Scalar());
      }
      if (names.size() != includes.size()) names.clear();
    }
    if (names.empty()) {
      throw ConfigError(file + ": " + childPathOf(path, kIncludeKey) +
                        ": expected a file name or a list of file names");
    }
    return names;
  }

  // Adds the keys of `fragment` (from `source`) to `merged`; a key two fragments both give with
  // different values is a conflict.
  void mergeFragment(YAML::Node* merged, const YAML::Node& fragment, const std::string& source,
                     const std::string& path, std::map<std::string, std::string>* origin) {
    for (const auto& entry : fragment) {
      const std::string key = entry.first.as<std::string>();
      const std::string child_path = childPathOf(path, key);
      const YAML::Node existing = (*merged)[key];
      if (!existing.IsDefined()) {
        (*merged)[key] = entry.second;
        (*origin)[key] = source;
        provenance[child_path] = source;
        continue;
      }
      if (existing.IsMap() && entry.second.IsMap()) {
        YAML::Node nested = existing;
        std::map<std::string, std::string> nested_origin;
        for (const auto& sub : existing)
          nested_origin[sub.first.as<std::string>()] = (*origin)[key];
        mergeFragment(&nested, entry.second, source, child_path, &nested_origin);
        (*merged)[key] = nested;
        continue;
      }
      if (emitted(existing) != emitted(entry.second)) {
        throw ConfigError(source + ": " + child_path + ": conflicts with the value included from " +
                          (*origin)[key] + " (" + describe(existing) + " vs " +
                          describe(entry.second) + "); set it in the including file to choose");
      }
    }
  }

  // The including file's own `key` overrides what the fragments gave (maps merge key by key; a
  // map cannot be replaced by a scalar or a list, nor the other way round).
  void overlay(YAML::Node* merged, const std::string& key, const YAML::Node& value,
               const std::string& file, const std::string& path,
               const std::map<std::string, std::string>& origin) {
    const YAML::Node existing = (*merged)[key];
    if (existing.IsDefined() && !existing.IsNull() && !value.IsNull() &&
        existing.IsMap() != value.IsMap()) {
      const auto from = origin.find(key);
      throw ConfigError(file + ": " + path + ": cannot override " + describe(existing) +
                        " included from " + (from == origin.end() ? "?" : from->second) + " with " +
                        describe(value));
    }
    if (existing.IsDefined() && existing.IsMap() && value.IsMap()) {
      // The map's keys keep the fragment they came from; the ones this file gives are its own.
      const auto whole = provenance.find(path);
      if (whole != provenance.end()) {
        const std::string fragment = whole->second;
        provenance.erase(whole);
        for (const auto& entry : existing) {
          provenance.emplace(childPathOf(path, entry.first.as<std::string>()), fragment);
        }
      }
      YAML::Node nested = existing;
      for (const auto& entry : value) {
        const std::string sub = entry.first.as<std::string>();
        overlay(&nested, sub, entry.second, file, childPathOf(path, sub), {});
      }
      (*merged)[key] = nested;
    } else {
      (*merged)[key] = value;
      eraseProvenance(path);
    }
  }

  // An overriding value is the including file's: forget what an include said for that path.
  void eraseProvenance(const std::string& path) {
    for (auto it = provenance.begin(); it != provenance.end();) {
      const std::string& key = it->first;
      const bool under =
          key == path || (key.size() > path.size() && key.compare(0, path.size(), path) == 0 &&
                          (key[path.size()] == '.' || key[path.size()] == '['));
      it = under ? provenance.erase(it) : std::next(it);
    }
  }
};

}  // namespace

YAML::Node resolvedFile(const std::string& file) {
  FragmentResolver resolver;
  return resolver.resolve(parseFile(file), file, "", 0);
}

Node loadFile(const std::string& file) {
  FragmentResolver resolver;
  YAML::Node document = resolver.resolve(parseFile(file), file, "", 0);
  std::shared_ptr<const Provenance> provenance;
  if (!resolver.provenance.empty()) {
    provenance = std::make_shared<const Provenance>(std::move(resolver.provenance));
  }
  return Node(document, file, "", provenance);
}

Node loadString(const std::string& text, const std::string& source) {
  try {
    // The same resolution as a file's (`include:`, `robot: <name>`), relative to the source's
    // folder (the working directory for a bare name), then the configs folder.
    FragmentResolver resolver;
    YAML::Node document = resolver.resolve(YAML::Load(text), source, "", 0);
    std::shared_ptr<const Provenance> provenance;
    if (!resolver.provenance.empty()) {
      provenance = std::make_shared<const Provenance>(std::move(resolver.provenance));
    }
    return Node(document, source, "", provenance);
  } catch (const YAML::ParserException& error) {
    throw ConfigError(source + ": YAML syntax error at line " +
                      std::to_string(error.mark.line + 1) + ", column " +
                      std::to_string(error.mark.column + 1) + ": " + error.msg);
  }
}

}  // namespace jolt::config
