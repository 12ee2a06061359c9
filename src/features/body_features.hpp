// The paper's feature vector (section 4.1): the 14 feature joints' positions in the
// body-centred frame of each frame, in metres.
//
// Body-centred frame: origin at the root (pelvis) joint; +Y the world's up; +Z the
// root's facing direction projected onto the ground plane; +X = Y x Z, which is the
// character's left (right-handed). The root's facing direction is the rest pose's
// forward direction carried by the root's rotation (see rest_forward()), so turning
// the whole clip about the vertical axis or moving it leaves the features unchanged.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

#include "features/feature_joints.hpp"
#include "skeleton/clip.hpp"

namespace ps {

// frames x 42, row-major: joint k of frame f at columns 3k..3k+2 (x, y, z).
using FeatureMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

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
  std::vector<int> needed_;        // joints to pose, ascending (parents first)
  std::vector<int> slot_of_joint_; // joint -> slot in the scratch arrays, -1 if unused
};

// The body-centred frame of one pose: rotation taking world vectors into it, given
// the root's world rotation.
Mat3 body_frame_from_root(const Quat& root_world_rotation, const Vec3& rest_forward,
                          const Vec3& rest_left);

}  // namespace ps
