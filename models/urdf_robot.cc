#include "models/urdf_robot.h"

#include <cmath>
#include <mutex>
#include <set>

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include "common/input_error.h"

namespace rlc {
namespace {

constexpr std::size_t kMaxUrdfBytes = 1u << 20;

struct Vec3 {
  double x, y, z;
};
Vec3 Of(const urdf::Vector3& v) { return {v.x, v.y, v.z}; }
double Dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Vec3 Cross(const Vec3& a, const Vec3& b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
Vec3 Rotate(const urdf::Rotation& r, const Vec3& v) {
  const urdf::Vector3 out = r * urdf::Vector3(v.x, v.y, v.z);
  return {out.x, out.y, out.z};
}

// The plane of motion: the common joint axis a, vertical z, forward h = a x z.
struct Plane {
  Vec3 axis, vertical{0, 0, 1}, forward;
  // A URDF vector as (along, across) in a frame of the plane.
  PlanarVector Local(const Vec3& v) const { return {Dot(v, vertical), Dot(v, forward)}; }
  // The angle of a rotation about the axis (the planar link convention: z turns towards h), or
  // nullopt when it also turns out of the plane.
  std::optional<double> Angle(const urdf::Rotation& r) const {
    const Vec3 a = Rotate(r, axis);
    if (std::fabs(Dot(a, axis) - 1.0) > 1e-9) return std::nullopt;
    const Vec3 z = Rotate(r, vertical);
    return std::atan2(Dot(z, forward), Dot(z, vertical));
  }
};

// A 2-D frame inside a moving link's frame: where it is and how it is turned.
struct Frame {
  PlanarVector origin;
  double angle = 0.0;
  // A vector of this frame in the moving link's frame.
  PlanarVector Apply(const PlanarVector& v) const {
    const double s = std::sin(angle), c = std::cos(angle);
    return {origin.along + v.along * c - v.across * s, origin.across + v.along * s + v.across * c};
  }
};

class UrdfReader {
 public:
  UrdfReader(const urdf::ModelInterface& model, const std::string& pointer, std::set<std::string> unactuated,
             PlanarRobotDescription* d)
      : model_(model), pointer_(pointer), unactuated_(std::move(unactuated)), d_(d) {}

  void Read(const std::string& base_coordinate) {
    const urdf::LinkConstSharedPtr root = model_.getRoot();
    if (!root) throw InputError(pointer_, "has no root link");
    FindPlane();
    PlanarLink base;
    base.name = root->name;
    base.coordinate = base_coordinate.empty() ? root->name + "_angle" : base_coordinate;
    d_->links.push_back(base);
    Visit(*root, 0, Frame{});
    for (const std::string& name : unactuated_) {
      throw InputError(pointer_, "lists \"" + name + "\" as unactuated, but it names no actuated joint of the document");
    }
  }

 private:
  // The common axis of the revolute joints: +-x or +-y.
  void FindPlane() {
    std::optional<Vec3> axis;
    for (const auto& [name, joint] : model_.joints_) {
      if (joint->type != urdf::Joint::REVOLUTE && joint->type != urdf::Joint::CONTINUOUS) continue;
      Vec3 a = Of(joint->axis);
      const double norm = std::sqrt(Dot(a, a));
      a = {a.x / norm, a.y / norm, a.z / norm};
      if (!axis) {
        const bool horizontal_unit = std::fabs(std::fabs(a.x) + std::fabs(a.y) - 1.0) < 1e-9 && std::fabs(a.z) < 1e-9 &&
                                     (std::fabs(a.x) < 1e-9 || std::fabs(a.y) < 1e-9);
        if (!horizontal_unit) {
          throw InputError(pointer_, "joint \"" + name + "\" turns about (" + std::to_string(a.x) + ", " +
                                         std::to_string(a.y) + ", " + std::to_string(a.z) +
                                         "): a planar robot's joints turn about one horizontal axis, +-x or +-y");
        }
        axis = Vec3{std::round(a.x), std::round(a.y), 0.0};
      }
    }
    if (!axis) throw InputError(pointer_, "has no revolute joint");
    plane_.axis = *axis;
    plane_.forward = Cross(plane_.axis, plane_.vertical);
  }

  void AddInertial(const urdf::Link& link, int moving, const Frame& frame) {
    if (!link.inertial || link.inertial->mass == 0.0) return;
    const urdf::Inertial& in = *link.inertial;
    if (in.mass < 0.0) throw InputError(pointer_, "link \"" + link.name + "\" has a negative mass");
    const PlanarVector com = frame.Apply(plane_.Local(Of(in.origin.position)));
    // The inertia about the axis, in the link frame (the inertial frame may be turned).
    const Vec3 a = Rotate(in.origin.rotation.GetInverse(), plane_.axis);
    const double inertia = a.x * (in.ixx * a.x + in.ixy * a.y + in.ixz * a.z) +
                           a.y * (in.ixy * a.x + in.iyy * a.y + in.iyz * a.z) +
                           a.z * (in.ixz * a.x + in.iyz * a.y + in.izz * a.z);
    if (inertia < 0.0) throw InputError(pointer_, "link \"" + link.name + "\" has a negative inertia about the joint axis");
    PlanarLink& l = d_->links[moving];
    if (l.mass == 0.0 && l.point_masses.empty() && &link == model_.getLink(l.name).get()) {
      l.mass = in.mass;
      l.center_of_mass = com;
    } else {
      l.point_masses.push_back({in.mass, com});  // a body fixed to the moving link
    }
    l.inertia += inertia;  // a rigidly attached body spins with the link
  }

  void Visit(const urdf::Link& link, int moving, const Frame& frame) {
    AddInertial(link, moving, frame);
    for (const urdf::JointSharedPtr& joint : link.child_joints) {
      const urdf::LinkConstSharedPtr child = model_.getLink(joint->child_link_name);
      const urdf::Pose& pose = joint->parent_to_joint_origin_transform;
      const std::optional<double> turn = plane_.Angle(pose.rotation);
      if (!turn) throw InputError(pointer_, "joint \"" + joint->name + "\" turns its frame out of the plane of motion");
      const PlanarVector at = frame.Apply(plane_.Local(Of(pose.position)));
      if (std::fabs(Dot(Of(pose.position), plane_.axis)) > 1e-9) {
        // Off-plane offsets along the axis do not change planar motion; accepted silently would hide
        // a misdescribed robot, so they are refused.
        throw InputError(pointer_, "joint \"" + joint->name + "\" sits off the plane of motion (along the joint axis)");
      }
      const Frame child_frame{at, frame.angle + *turn};
      switch (joint->type) {
        case urdf::Joint::FIXED:
          d_->links[moving].points[child->name] = at;
          Visit(*child, moving, child_frame);
          break;
        case urdf::Joint::REVOLUTE:
        case urdf::Joint::CONTINUOUS: {
          Vec3 a = Of(joint->axis);
          const double norm = std::sqrt(Dot(a, a));
          const double along_axis = Dot(a, plane_.axis) / norm;
          if (std::fabs(std::fabs(along_axis) - 1.0) > 1e-9) {
            throw InputError(pointer_, "joint \"" + joint->name + "\" turns about another axis than the robot's other joints");
          }
          PlanarLink l;
          l.name = child->name;
          l.parent = moving;
          l.joint = at;
          l.coordinate = joint->name;
          l.coordinate_sign = along_axis > 0 ? 1.0 : -1.0;
          l.angle_offset = child_frame.angle;
          d_->links.push_back(l);
          const int index = static_cast<int>(d_->links.size()) - 1;
          const double effort = joint->limits ? joint->limits->effort : 0.0;
          if (unactuated_.erase(joint->name) == 0 && effort > 0.0) {
            d_->actuators.push_back({joint->name, index, -effort, effort});
          }
          Visit(*child, index, Frame{});
          break;
        }
        default:
          throw InputError(pointer_, "joint \"" + joint->name +
                                         "\" is neither revolute, continuous nor fixed (a planar robot's joints turn)");
      }
    }
  }

  const urdf::ModelInterface& model_;
  std::string pointer_;
  std::set<std::string> unactuated_;
  PlanarRobotDescription* d_;
  Plane plane_;
};

// liburdfdom reports through console_bridge's process-wide handler: one parse at a time, and its
// messages kept for the error.
class Collect : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR && messages.size() < 400) messages += text + " ";
  }
  std::string messages;
};

}  // namespace

void ReadUrdfLinks(JsonObjectReader& root, PlanarRobotDescription* d) {
  const std::string pointer = root.PointerTo("urdf");
  const std::string text = root.String("urdf");
  if (text.size() > kMaxUrdfBytes) throw InputError(pointer, "must be at most 1 MiB");
  std::set<std::string> unactuated;
  if (const nlohmann::json* list = root.Child("unactuated")) {
    const std::string at = root.PointerTo("unactuated");
    if (!list->is_array()) throw InputError(at, "must be an array of joint names");
    for (std::size_t i = 0; i < list->size(); ++i) {
      if (!(*list)[i].is_string()) throw InputError(at + "/" + std::to_string(i), "must be a joint name");
      unactuated.insert((*list)[i].get<std::string>());
    }
  }
  const std::string base = root.String("base_coordinate", "");
  urdf::ModelInterfaceSharedPtr model;
  std::string messages;
  {
    static std::mutex mutex;
    const std::lock_guard<std::mutex> lock(mutex);
    Collect collect;
    console_bridge::useOutputHandler(&collect);
    try {
      model = urdf::parseURDF(text);
    } catch (const std::exception& e) {
      collect.messages += e.what();
    }
    console_bridge::restorePreviousOutputHandler();
    messages = collect.messages;
  }
  if (!model) throw InputError(pointer, "is not a URDF document the parser accepts" + (messages.empty() ? "" : ": " + messages));
  d->relative_angles = true;
  UrdfReader(*model, pointer, std::move(unactuated), d).Read(base);
  std::set<std::string> coordinates;
  for (const PlanarLink& l : d->links) {
    if (!coordinates.insert(l.coordinate).second) {
      throw InputError(root.PointerTo("base_coordinate"), "names coordinate \"" + l.coordinate + "\", a joint's name already");
    }
  }
  if (d->actuators.empty()) throw InputError(pointer, "has no actuated joint (no joint with an effort limit)");
  double total = 0.0;
  for (const PlanarLink& l : d->links) {
    total += l.mass;
    for (const auto& pm : l.point_masses) total += pm.mass;
  }
  if (!(total > 0.0)) throw InputError(pointer, "must carry some mass (no link has an inertial mass)");
}

}  // namespace rlc
