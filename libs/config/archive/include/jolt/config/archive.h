// Typed configuration structs (Drake's `Serialize` idiom): a config struct declares its fields
// once, with their defaults as member initialisers and what each field accepts beside it,
//
//   struct JointPositionLimitConfig {
//     double margin = 0.05;  // [rad]
//     double gain = 5.0;     // [1/s]
//     void Serialize(config::Archive* a) {
//       a->Visit("margin", &margin, config::Range(0.0, 1.0));
//       a->Visit("gain", &gain, config::Range(1e-3, 1e4));
//     }
//   };
//
// and one generic loader (jolt/config/yaml_archive.h: config::load<T>(node)) reads any such
// struct from YAML: the allowed keys are the visited names, missing required keys, values out of
// range, wrong sizes and unknown keys are errors naming file, key path and value. The same
// Serialize drives other archives (the YAML writer, documentation), so a field's default, range
// and name are never written twice.
//
// This header has no YAML inside: libraries whose public headers hold config structs (the
// control core, the kinds) depend on it only.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <functional>
#include <initializer_list>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace jolt::config {

// Sizes the archive knows and the struct does not (a vector with one value per joint).
enum class Dim { kNone, kJoints };

// What a field accepts. Build with the helpers below and chain: Range(0, 1).required().
struct FieldSpec {
  bool is_required = false;
  double min = -std::numeric_limits<double>::infinity();  // numbers (each element): >= min
  double max = std::numeric_limits<double>::infinity();   // <= max
  bool broadcasts = false;           // vectors: a single number fills every element
  int size = -1;                     // vectors: exact length (-1: any, or implied by the type)
  Dim dim = Dim::kNone;              // vectors: length from the archive (e.g. the joint count)
  bool is_unit = false;              // 3-vectors: non-zero, normalised on load
  std::vector<std::string> choices;  // strings, each string of a list: one of these (empty: any)
  bool is_non_empty = false;         // strings and lists: not empty

  FieldSpec required() const {
    return with([](FieldSpec& s) { s.is_required = true; });
  }
  FieldSpec broadcast() const {
    return with([](FieldSpec& s) { s.broadcasts = true; });
  }
  FieldSpec sized(Dim d) const {
    return with([d](FieldSpec& s) { s.dim = d; });
  }
  FieldSpec sized(int n) const {
    return with([n](FieldSpec& s) { s.size = n; });
  }
  FieldSpec unit() const {
    return with([](FieldSpec& s) { s.is_unit = true; });
  }
  FieldSpec nonEmpty() const {
    return with([](FieldSpec& s) { s.is_non_empty = true; });
  }

 private:
  template <class Change>
  FieldSpec with(Change change) const {
    FieldSpec copy = *this;
    change(copy);
    return copy;
  }
};

inline FieldSpec Required() { return FieldSpec{}.required(); }
inline FieldSpec Range(double lo, double hi) {
  FieldSpec spec;
  spec.min = lo;
  spec.max = hi;
  return spec;
}
inline FieldSpec AtLeast(double lo) { return Range(lo, std::numeric_limits<double>::infinity()); }
inline FieldSpec NonNegative() { return AtLeast(0.0); }
inline FieldSpec Unit() { return FieldSpec{}.unit(); }
inline FieldSpec NonEmpty() { return FieldSpec{}.nonEmpty(); }
inline FieldSpec OneOf(std::initializer_list<const char*> choices) {
  FieldSpec spec;
  for (const char* choice : choices) spec.choices.emplace_back(choice);
  return spec;
}
// One value per joint of the robot (the archive knows the count), a single number filling all.
inline FieldSpec PerJoint(const FieldSpec& spec = FieldSpec{}) {
  return spec.sized(Dim::kJoints).broadcast();
}

// A unit quaternion (w, x, y, z) in YAML, normalised on load (zero norm is an error).
using Quaternion = Eigen::Quaterniond;

// A position and an orientation: YAML {position: [x, y, z], orientation: [w, x, y, z]}, or as a
// flat list [x, y, z, qw, qx, qy, qz] where the field allows it (Archive::VisitPose).
struct Pose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  Eigen::Isometry3d isometry() const {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.translation() = position;
    pose.linear() = orientation.toRotationMatrix();
    return pose;
  }
};

// The visitor every config struct's Serialize is written against. Concrete archives (the YAML
// reader and writer) implement the primitive visits; Visit() dispatches a field by its type.
class Archive {
 public:
  virtual ~Archive() = default;

  // --- primitives (implemented by each archive) ---
  virtual void visitNumber(const char* name, double* value, const FieldSpec& spec) = 0;
  virtual void visitInteger(const char* name, int64_t* value, const FieldSpec& spec) = 0;
  virtual void visitBool(const char* name, bool* value, const FieldSpec& spec) = 0;
  virtual void visitString(const char* name, std::string* value, const FieldSpec& spec) = 0;
  // A vector of numbers; `fixed_size` >= 0 for fixed-size types (then spec.size is ignored).
  virtual void visitNumbers(const char* name, Eigen::VectorXd* value, int fixed_size,
                            const FieldSpec& spec) = 0;
  virtual void visitStrings(const char* name, std::vector<std::string>* value,
                            const FieldSpec& spec) = 0;
  // Whether the field `name` is given (for optionals and presence-dependent defaults).
  virtual bool present(const char* name) const = 0;
  // Nested struct: `fields` visits its members on the child archive.
  virtual void visitStruct(const char* name, const FieldSpec& spec,
                           const std::function<void(Archive&)>& fields) = 0;
  // List of structs: `resize` sets the element count, `element(i, archive)` visits element i.
  virtual void visitList(const char* name, const FieldSpec& spec, size_t count,
                         const std::function<void(size_t)>& resize,
                         const std::function<void(size_t, Archive&)>& element) = 0;
  // A map of name -> struct, in file order: `resize(keys)` sets the names, `element(i, archive)`
  // visits entry i.
  virtual void visitMap(const char* name, const FieldSpec& spec,
                        const std::function<void(const std::vector<std::string>&)>& resize,
                        const std::function<void(size_t, Archive&)>& element) = 0;
  // A list of [a, b] string pairs.
  virtual void visitPairs(const char* name, std::vector<std::pair<std::string, std::string>>* pairs,
                          const FieldSpec& spec) = 0;
  // A map of name -> string ({VAR: value}); spec.choices/non_empty apply to the values.
  virtual void visitStringMap(const char* name, std::map<std::string, std::string>* map,
                              const FieldSpec& spec) = 0;
  // A field that is not visited this time (an absent optional) but is an allowed key.
  virtual void declare(const char* name) = 0;
  // Fails with this archive's location (file, key path) and `what`; never returns.
  [[noreturn]] virtual void fail(const char* name, const std::string& what) const = 0;

  // --- typed dispatch ---
  void Visit(const char* name, double* v, const FieldSpec& spec = {}) {
    visitNumber(name, v, spec);
  }
  void Visit(const char* name, int* v, const FieldSpec& spec = {}) {
    int64_t wide = *v;
    visitInteger(name, &wide, spec);
    *v = static_cast<int>(wide);
  }
  void Visit(const char* name, int64_t* v, const FieldSpec& spec = {}) {
    visitInteger(name, v, spec);
  }
  void Visit(const char* name, bool* v, const FieldSpec& spec = {}) { visitBool(name, v, spec); }
  void Visit(const char* name, std::string* v, const FieldSpec& spec = {}) {
    visitString(name, v, spec);
  }
  void Visit(const char* name, Eigen::VectorXd* v, const FieldSpec& spec = {}) {
    visitNumbers(name, v, -1, spec);
  }
  template <int N>
  void Visit(const char* name, Eigen::Matrix<double, N, 1>* v, const FieldSpec& spec = {}) {
    static_assert(N > 0, "fixed-size vectors only here");
    Eigen::VectorXd dynamic = *v;
    visitNumbers(name, &dynamic, N, spec);
    *v = dynamic;
  }
  void Visit(const char* name, std::vector<double>* v, const FieldSpec& spec = {}) {
    Eigen::VectorXd dynamic = Eigen::Map<const Eigen::VectorXd>(v->data(), v->size());
    visitNumbers(name, &dynamic, -1, spec);
    v->assign(dynamic.data(), dynamic.data() + dynamic.size());
  }
  void Visit(const char* name, std::vector<std::string>* v, const FieldSpec& spec = {}) {
    visitStrings(name, v, spec);
  }
  // Integers (each in the spec's range): a fractional number is an error naming the field.
  void Visit(const char* name, std::vector<int>* v, const FieldSpec& spec = {}) {
    Eigen::VectorXd dynamic(static_cast<Eigen::Index>(v->size()));
    for (size_t i = 0; i < v->size(); ++i) dynamic[static_cast<Eigen::Index>(i)] = (*v)[i];
    visitNumbers(name, &dynamic, -1, spec);
    std::vector<int> parsed;
    for (const double number : dynamic) {
      if (number != static_cast<double>(static_cast<int>(number))) {
        fail(name, "expected integers, got " + std::to_string(number));
      }
      parsed.push_back(static_cast<int>(number));
    }
    *v = std::move(parsed);
  }
  void Visit(const char* name, std::map<std::string, std::string>* v, const FieldSpec& spec = {}) {
    visitStringMap(name, v, spec);
  }
  void Visit(const char* name, std::vector<std::pair<std::string, std::string>>* v,
             const FieldSpec& spec = {}) {
    visitPairs(name, v, spec);
  }
  void Visit(const char* name, Eigen::Quaterniond* v, const FieldSpec& spec = {}) {
    Eigen::VectorXd wxyz(4);
    wxyz << v->w(), v->x(), v->y(), v->z();
    visitNumbers(name, &wxyz, 4, spec);
    const Eigen::Quaterniond q(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
    if (!(q.norm() > kMinimumQuaternionNorm)) fail(name, "quaternion (w, x, y, z) has zero norm");
    *v = q.normalized();
  }
  // A nested struct with its own Serialize.
  template <class T>
  auto Visit(const char* name, T* v, const FieldSpec& spec = {})
      -> decltype(v->Serialize(static_cast<Archive*>(nullptr)), void()) {
    visitStruct(name, spec, [v](Archive& child) { v->Serialize(&child); });
  }
  // A list of structs with their own Serialize.
  template <class T>
  auto Visit(const char* name, std::vector<T>* v, const FieldSpec& spec = {})
      -> decltype(std::declval<T&>().Serialize(static_cast<Archive*>(nullptr)), void()) {
    visitList(
        name, spec, v->size(), [v](size_t n) { v->resize(n); },
        [v](size_t i, Archive& child) { (*v)[i].Serialize(&child); });
  }
  // A map of name -> struct with its own Serialize, in file order.
  template <class T>
  auto Visit(const char* name, std::vector<std::pair<std::string, T>>* v,
             const FieldSpec& spec = {})
      -> decltype(std::declval<T&>().Serialize(static_cast<Archive*>(nullptr)), void()) {
    visitMap(
        name, spec,
        [v](const std::vector<std::string>& keys) {
          v->clear();
          for (const std::string& key : keys) v->emplace_back(key, T{});
        },
        [v](size_t i, Archive& child) { (*v)[i].second.Serialize(&child); });
  }
  // Optional: nullopt when absent; otherwise a T visited from a default-constructed one.
  template <class T>
  void Visit(const char* name, std::optional<T>* v, const FieldSpec& spec = {}) {
    if (!v->has_value() && !present(name)) {
      declare(name);
      return;
    }
    T value{};
    if constexpr (std::is_base_of_v<Eigen::MatrixBase<T>, T>) value.setZero();
    if constexpr (std::is_same_v<T, Eigen::Quaterniond>) value.setIdentity();
    if (v->has_value()) value = **v;
    Visit(name, &value, spec);
    *v = std::move(value);
  }
  // An enum (or any value) named by one of `names`.
  template <class E>
  void VisitChoice(const char* name, E* v, std::initializer_list<std::pair<const char*, E>> names,
                   const FieldSpec& spec = {}) {
    FieldSpec with_choices = spec;
    with_choices.choices.clear();
    std::string text;
    for (const auto& [label, value] : names) {
      with_choices.choices.emplace_back(label);
      if (value == *v) text = label;
    }
    visitString(name, &text, with_choices);
    for (const auto& [label, value] : names) {
      if (text == label) *v = value;
    }
  }
  // A pose given as {position, orientation} or, when `flat` is allowed, [x, y, z, qw, qx, qy, qz].
  void VisitPose(const char* name, Pose* pose, const FieldSpec& spec = {});

  static constexpr double kMinimumQuaternionNorm = 1e-6;
  static constexpr double kMinimumUnitNorm = 1e-9;  // a Unit() vector's norm before normalising
};

inline void Archive::VisitPose(const char* name, Pose* pose, const FieldSpec& spec) {
  Eigen::VectorXd flat(7);
  flat << pose->position, pose->orientation.w(), pose->orientation.x(), pose->orientation.y(),
      pose->orientation.z();
  visitNumbers(name, &flat, 7, spec);
  const Eigen::Quaterniond q(flat[3], flat[4], flat[5], flat[6]);
  if (!(q.norm() > kMinimumQuaternionNorm)) fail(name, "quaternion (w, x, y, z) has zero norm");
  pose->position = flat.head<3>();
  pose->orientation = q.normalized();
}

}  // namespace jolt::config
