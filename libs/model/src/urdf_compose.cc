#include "jolt/model/urdf_compose.h"

#include <tinyxml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include "jolt/model/model.h"

namespace jolt::model {
namespace {

// %.17g keeps every bit of a double (the placement must survive the round trip exactly).
std::string Num(double v) {
  if (v == 0.0) return "0";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

std::string Print(const TiXmlNode& node) {
  TiXmlPrinter printer;
  printer.SetIndent("  ");
  node.Accept(&printer);
  return printer.Str();
}

void Prefix(TiXmlElement* element, const char* attribute, const std::string& prefix) {
  if (element == nullptr) return;
  const char* value = element->Attribute(attribute);
  if (value != nullptr) element->SetAttribute(attribute, prefix + value);
}

void PrefixLink(TiXmlElement* link, const std::string& prefix) {
  Prefix(link, "name", prefix);
  for (const char* kind : {"collision", "visual"}) {
    for (TiXmlElement* geom = link->FirstChildElement(kind); geom;
         geom = geom->NextSiblingElement(kind)) {
      Prefix(geom, "name", prefix);
    }
  }
}

void PrefixJoint(TiXmlElement* joint, const std::string& prefix) {
  Prefix(joint, "name", prefix);
  Prefix(joint->FirstChildElement("parent"), "link", prefix);
  Prefix(joint->FirstChildElement("child"), "link", prefix);
  Prefix(joint->FirstChildElement("mimic"), "joint", prefix);
}

// The one link that is no joint's child (before prefixing).
std::string RootLink(const TiXmlElement& robot, const std::string& source) {
  std::set<std::string> links, children;
  for (const TiXmlElement* link = robot.FirstChildElement("link"); link;
       link = link->NextSiblingElement("link")) {
    if (link->Attribute("name")) links.insert(link->Attribute("name"));
  }
  for (const TiXmlElement* joint = robot.FirstChildElement("joint"); joint;
       joint = joint->NextSiblingElement("joint")) {
    const TiXmlElement* child = joint->FirstChildElement("child");
    if (child && child->Attribute("link")) children.insert(child->Attribute("link"));
  }
  std::vector<std::string> roots;
  for (const std::string& link : links) {
    if (!children.count(link)) roots.push_back(link);
  }
  if (roots.size() != 1) {
    throw ModelError(source + ": a composed part needs exactly one root link, found " +
                     std::to_string(roots.size()));
  }
  if (roots.front() == kComposedRootLink) {
    throw ModelError(source + ": its root link is '" + std::string(kComposedRootLink) +
                     "', which the composition adds itself (compose the robot without it)");
  }
  return roots.front();
}

// The fixed joint placing `child` at `base` in the world link: URDF rpy is R = Rz(y) Ry(p) Rx(r).
std::string MountJoint(const std::string& name, const std::string& child,
                       const Eigen::Isometry3d& base) {
  // Pitch in [-pi/2, pi/2] (Eigen's eulerAngles folds a pure yaw of -90 deg into (pi, pi, pi/2)).
  const Eigen::Matrix3d r = base.linear();
  const Eigen::Vector3d ypr(std::atan2(r(1, 0), r(0, 0)),
                            std::asin(std::clamp(-r(2, 0), -1.0, 1.0)),
                            std::atan2(r(2, 1), r(2, 2)));
  const Eigen::Vector3d& p = base.translation();
  return "<joint name=\"" + name + "\" type=\"fixed\"><parent link=\"" + kComposedRootLink +
         "\"/><child link=\"" + child + "\"/><origin xyz=\"" + Num(p.x()) + " " + Num(p.y()) + " " +
         Num(p.z()) + "\" rpy=\"" + Num(ypr[2]) + " " + Num(ypr[1]) + " " + Num(ypr[0]) +
         "\"/></joint>\n";
}

class Composer {
 public:
  void Add(int index, const UrdfPart& part) {
    if (part.prefix.empty()) throw ModelError(part.source + ": empty prefix");
    if (!prefixes_.insert(part.prefix).second) {
      throw ModelError(part.source + ": prefix '" + part.prefix + "' is used twice");
    }
    TiXmlDocument document;
    document.Parse(part.urdf.c_str());
    if (document.Error()) {
      throw ModelError(part.source + ": cannot parse the URDF: " + document.ErrorDesc());
    }
    TiXmlElement* robot = document.FirstChildElement("robot");
    if (robot == nullptr) throw ModelError(part.source + ": no <robot> element");
    const std::string root = RootLink(*robot, part.source);
    for (TiXmlElement* element = robot->FirstChildElement(); element;
         element = element->NextSiblingElement()) {
      const std::string tag = element->ValueStr();
      if (tag == "link") {
        PrefixLink(element, part.prefix);
        body_ << Print(*element);
      } else if (tag == "joint") {
        PrefixJoint(element, part.prefix);
        body_ << Print(*element);
      } else if (tag == "material") {
        KeepOnce(&materials_, element->Attribute("name") ? element->Attribute("name") : "",
                 Print(*element), part.source, "material");
      } else if (tag == "mujoco") {
        KeepOnce(&mujoco_, "mujoco", Print(*element), part.source, "<mujoco> element");
      } else {
        throw ModelError(part.source + ": top-level <" + tag +
                         "> is not supported by robot composition");
      }
    }
    mounts_ << MountJoint(mountJointName(index, part.prefix), part.prefix + root, part.base);
  }

  std::string Write(const std::string& name) const {
    std::ostringstream out;
    out << "<?xml version=\"1.0\"?>\n<!-- GENERATED by jolt::model::composeUrdf at build time "
           "(sim/models): do not edit, edit the robot profile's compose: list. -->\n"
        << "<robot name=\"" << name << "\">\n";
    for (const auto& [unused, text] : mujoco_) out << text;
    for (const auto& [unused, text] : materials_) out << text;
    out << "<link name=\"" << kComposedRootLink << "\"/>\n" << mounts_.str() << body_.str();
    out << "</robot>\n";
    return out.str();
  }

 private:
  static void KeepOnce(std::map<std::string, std::string>* kept, const std::string& key,
                       const std::string& text, const std::string& source, const char* what) {
    const auto [it, inserted] = kept->emplace(key, text);
    if (!inserted && it->second != text) {
      throw ModelError(source + ": " + what + " '" + key +
                       "' differs from the one an earlier part defines");
    }
  }

  std::set<std::string> prefixes_;
  std::map<std::string, std::string> materials_, mujoco_;
  std::ostringstream mounts_, body_;
};

}  // namespace

std::string mountJointName(int index, const std::string& prefix) {
  char number[8];
  std::snprintf(number, sizeof(number), "%02d", index);
  return "mount" + std::string(number) + "_" + prefix + "base";
}

std::string composeUrdf(const std::string& name, const std::vector<UrdfPart>& parts) {
  if (parts.empty()) throw ModelError("robot '" + name + "': nothing to compose");
  if (static_cast<int>(parts.size()) > kMaxComposedParts) {
    throw ModelError("robot '" + name + "': " + std::to_string(parts.size()) + " parts, at most " +
                     std::to_string(kMaxComposedParts));
  }
  Composer composer;
  for (size_t i = 0; i < parts.size(); ++i) composer.Add(static_cast<int>(i), parts[i]);
  return composer.Write(name);
}

}  // namespace jolt::model
