// The paper's feature vector (section 4.1): the 14 feature joints' positions in the
// body-centred frame of each frame, in metres.
//
// Body-centred frame: origin at the root (pelvis) joint; +Y the rig's up; +Z the
// pelvis's facing direction in the ground plane; +X = Y x Z the character's left.
// The facing is the rest pose's forward carried by the pelvis's basis, which each
// frame's root and hip positions give (the hips' left, then the shoulders', when the
// pelvis faces straight up or down), so that it keeps the root's heading without
// reading the root's rotation: turning or moving the whole clip, or re-expressing
// the same motion on a rig with other bone axes, another up axis or unit, or other
// arms at rest, leaves the features unchanged. The rig's up is the world axis its
// rest pose stands along (a Z-up rig's +Z), or, for a rest pose that does not stand
// (every bone along one axis), the axis the clip's neck stands above its feet
// along; such a rig's pelvis faces its own way (its left crossed with its up).
#pragma once

#include <optional>
#include <utility>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "features/feature_joints.hpp"
#include "skeleton/clip.hpp"

namespace ps {

// frames x 42, row-major: joint k of frame f at columns 3k..3k+2 (x, y, z).
using FeatureMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The joints the body-centred frame is measured from, in the world.
struct BodyPoints {
  Vec3 root, left_hip, right_hip, left_shoulder, right_shoulder;
};
// How a rig's pelvis faces, in the pelvis's basis (see pelvis_basis).
struct PelvisFacing {
  Vec3 facing = Vec3::UnitZ();
  double up_sign = 1.0;  // +1: the root stands above the hips' midpoint
};

// Computes features for clips of one skeleton. Build once per skeleton (it finds the
// joints the features need and their ancestors), then run on any number of frames.
class FeatureExtractor {
 public:
  static Expected<FeatureExtractor> create(std::shared_ptr<const Skeleton> skeleton,
                                           const JointMapping* mapping = nullptr);

  const FeatureJointMap& joint_map() const { return map_; }
  // The root's forward direction at rest, in the root's frame: (left hip - right
  // hip) x up, which is +Z for CMU and most BVH skeletons.
  const Vec3& rest_forward() const { return rest_forward_; }
  // The rig's up at rest (+Y for CMU, +Z for a Z-up rig), and whether its rest pose
  // stands at all: when it does not, each clip's up is measured from its motion.
  const Vec3& rest_up() const { return rest_up_; }
  bool rest_stands() const { return rest_stands_; }
  // The rest pose's forward in the pelvis's basis, which the features' facing
  // follows: (0, 0, 1) and the root above the hips when the rest pose does not stand.
  const PelvisFacing& pelvis_facing() const { return pelvis_; }
  // The up of a clip on this skeleton: rest_up() if the rest pose stands, else the
  // world axis along which the clip's neck is, on average, above its feet.
  Vec3 clip_up(const Clip& clip) const;
  // The up and the pelvis's facing the features of a clip on this skeleton use:
  // rest_up() and pelvis_facing() if the rest pose stands, else both measured from
  // the clip (its pelvis facing as it does on average, as a standing rest pose's
  // forward is measured), since such a rig has no standing pose to say where it faces.
  std::pair<Vec3, PelvisFacing> clip_body(const Clip& clip) const;

  // Features of frames [first, first + out.rows()) of the clip into `out`
  // (out.cols() == kFeatureDims). The clip must use this extractor's skeleton.
  void run(const Clip& clip, int first, Eigen::Ref<FeatureMatrix> out) const;
  FeatureMatrix run(const Clip& clip) const;
  // The same, and each frame's body-centred frame in the world (`roots`, frames x 4:
  // the root's world position x, y, z in metres and its heading in radians about +Y,
  // 0 facing +Z), which the features leave out: world joint = Ry(heading) * feature
  // joint + position. For previews in which walks travel.
  void run(const Clip& clip, int first, Eigen::Ref<FeatureMatrix> out,
           Eigen::Ref<Eigen::MatrixX4f> roots) const;

 private:
  void run_frames(const Clip& clip, int first, Eigen::Ref<FeatureMatrix> out,
                  Eigen::Ref<Eigen::MatrixX4f>* roots) const;

  std::shared_ptr<const Skeleton> skeleton_;
  FeatureJointMap map_;
  Vec3 rest_forward_ = Vec3::UnitZ();
  Vec3 rest_left_ = Vec3::UnitX();
  Vec3 rest_up_ = Vec3::UnitY();
  PelvisFacing pelvis_;
  bool rest_stands_ = true;
  std::vector<int> needed_;        // joints to pose, ascending (parents first)
  std::vector<int> slot_of_joint_; // joint -> slot in the scratch arrays, -1 if unused
};

// v less its part along `up` (unit): its projection on the ground plane.
inline Vec3 along_ground(const Vec3& v, const Vec3& up) { return v - v.dot(up) * up; }
// The pelvis's own basis (columns: the hips' left; up_sign times the root's height
// above the hips' midpoint, made perpendicular to them; their cross product), or
// none when the root lies on the hips' line.
std::optional<Mat3> pelvis_basis(const Vec3& root, const Vec3& left_hip, const Vec3& right_hip,
                                 double up_sign);
// The body-centred frame from the pose's joint positions: facing the pelvis's way
// when the pose has a pelvis that does not face straight up or down; else left from
// the hips (the shoulders when the hips stand on end), `previous_left` when both do.
Mat3 body_frame_from_positions(const BodyPoints& points, const PelvisFacing& pelvis, const Vec3& up,
                               const Vec3& previous_left);
// How a standing rest pose's pelvis faces (rest joint positions, the rig's up): the
// rest forward, (left hip - right hip) x up on the ground, in the rest pelvis's basis;
// the default (facing its own way) when the rest pose has no pelvis or level hips.
PelvisFacing pelvis_facing_at_rest(const Vec3& root, const Vec3& left_hip, const Vec3& right_hip, const Vec3& up);
// The nearest of +-X, +-Y, +-Z when within about 25 degrees of `direction`, else the
// direction itself, unit length.
Vec3 snap_to_axis(const Vec3& direction);

}  // namespace ps
