// The one generic loader of typed config structs (jolt/config/archive.h) from YAML:
//
//   const JointPositionLimitConfig c = config::load<JointPositionLimitConfig>(node);
//   config::load(node, &c, {.joints = model.nv()}, {"type"});   // "type" allowed besides
//
// Fields the YAML leaves out keep their defaults (the struct's initialisers). Errors are
// ConfigError naming the file, the key path and the value, e.g.
//   configs/demo.yaml: controller.qp.constraints.joint_position.margin: expected a number in
//   [0, 1], got '2'
//   configs/demo.yaml: controller.qp.constraints.joint_position: unknown key 'margn' (allowed:
//   margin, gain, enabled)
#pragma once

#include <initializer_list>
#include <string>
#include <vector>

#include "jolt/config/archive.h"
#include "jolt/config/config.h"

namespace jolt::config {

// Lengths of the Dim-sized vectors (-1: unknown, then any length is accepted).
struct Dimensions {
  int joints = -1;
  int of(Dim dim) const { return dim == Dim::kJoints ? joints : -1; }
};

class YamlReader final : public Archive {
 public:
  // `node` may be undefined (a section left out): every field keeps its default.
  YamlReader(Node node, Dimensions dimensions);

  // Throws naming the first key of the map that no Visit asked for and is not in `extra`.
  void checkUnknownKeys(const std::vector<std::string>& extra = {}) const;
  const Node& node() const { return node_; }

  void visitNumber(const char* name, double* value, const FieldSpec& spec) override;
  void visitInteger(const char* name, int64_t* value, const FieldSpec& spec) override;
  void visitBool(const char* name, bool* value, const FieldSpec& spec) override;
  void visitString(const char* name, std::string* value, const FieldSpec& spec) override;
  void visitNumbers(const char* name, Eigen::VectorXd* value, int fixed_size,
                    const FieldSpec& spec) override;
  void visitStrings(const char* name, std::vector<std::string>* value,
                    const FieldSpec& spec) override;
  bool present(const char* name) const override;
  void visitStruct(const char* name, const FieldSpec& spec,
                   const std::function<void(Archive&)>& fields) override;
  void visitList(const char* name, const FieldSpec& spec, size_t count,
                 const std::function<void(size_t)>& resize,
                 const std::function<void(size_t, Archive&)>& element) override;
  void visitMap(const char* name, const FieldSpec& spec,
                const std::function<void(const std::vector<std::string>&)>& resize,
                const std::function<void(size_t, Archive&)>& element) override;
  void visitPairs(const char* name, std::vector<std::pair<std::string, std::string>>* pairs,
                  const FieldSpec& spec) override;
  void visitStringMap(const char* name, std::map<std::string, std::string>* map,
                      const FieldSpec& spec) override;
  void declare(const char* name) override;
  [[noreturn]] void fail(const char* name, const std::string& what) const override;

 private:
  // The child `name`, remembered as visited; undefined when absent (a required one fails).
  Node child(const char* name, const FieldSpec& spec);
  void checkNumber(const Node& where, double value, const FieldSpec& spec) const;

  Node node_;
  Dimensions dimensions_;
  std::vector<std::string> visited_;
};

// Reads `value` (whose members hold the defaults) from `node`; unknown keys other than
// `extra_keys` are errors.
template <class T>
void load(const Node& node, T* value, const Dimensions& dimensions = {},
          const std::vector<std::string>& extra_keys = {}) {
  YamlReader reader(node, dimensions);
  value->Serialize(&reader);
  reader.checkUnknownKeys(extra_keys);
}

template <class T>
T load(const Node& node, const Dimensions& dimensions = {},
       const std::vector<std::string>& extra_keys = {}) {
  T value{};
  load(node, &value, dimensions, extra_keys);
  return value;
}

}  // namespace jolt::config
