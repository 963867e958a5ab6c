// Pose descriptor invariances on a synthetic skeleton: version 2 (bone
// directions with context) and version 1 (joint positions), which old
// catalogs still hold.
#include "kinesphere/descriptor.h"

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "kinesphere/motion.h"
#include "test_support.h"

namespace kinesphere {
namespace {

using J = CanonicalJoint;
using Pose = std::vector<double>;  // point_count * 3

// A CMU-named skeleton (plus two collars that the map must ignore) in cm,
// y-up, performer facing +z, left on +x.
const std::vector<std::string>& Names() {
  static const std::vector<std::string> names = {
      "Hips",          "Spine1",   "Neck",         "Head",
      "LeftShoulder",  "LeftArm",  "LeftForeArm",  "LeftHand",
      "RightShoulder", "RightArm", "RightForeArm", "RightHand",
      "LeftUpLeg",     "LeftLeg",  "LeftFoot",     "LeftToeBase",
      "RightUpLeg",    "RightLeg", "RightFoot",    "RightToeBase"};
  return names;
}

// A standing pose with the left arm raised sideways and some noise.
Pose BasePose(unsigned seed, bool arm_up = true, double noise_cm = 1.5) {
  const double p[][3] = {{0, 100, 0},
                         {0, 130, 0},
                         {0, 150, 2},
                         {0, 165, 3},
                         {5, 148, 0},
                         {18, 145, 0},
                         {arm_up ? 30.0 : 20.0, arm_up ? 165.0 : 118.0, 0},
                         {arm_up ? 38.0 : 21.0, arm_up ? 188.0 : 93.0, 0},
                         {-5, 148, 0},
                         {-18, 145, 0},
                         {-20, 118, 3},
                         {-21, 93, 6},
                         {9, 95, 0},
                         {10, 52, 4},
                         {10, 9, 0},
                         {10, 2, 14},
                         {-9, 95, 0},
                         {-12, 52, -2},
                         {-13, 9, -6},
                         {-13, 2, 8}};
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, noise_cm);
  Pose out;
  for (const auto& v : p)
    for (int a = 0; a < 3; ++a) out.push_back(v[a] + noise(rng));
  return out;
}

SkeletonMap Map() {
  Result<SkeletonMap> m = MapSkeleton(Names());
  EXPECT_TRUE(m.ok()) << m.status().message();
  return *m;
}

std::vector<float> Describe(const Pose& pose, Unit unit = Unit::kCentimetre,
                            UpAxis up = UpAxis::kY, double size = 0) {
  Result<std::vector<float>> d = ComputeDescriptorV1(
      pose.data(), Names().size(), nullptr, Map(), unit, up, size);
  EXPECT_TRUE(d.ok()) << d.status().message();
  return d.ok() ? *d : std::vector<float>();
}

// Version 1 with the frame's own body size (for comparisons with version 2).
std::vector<float> DescribeV1Like(const Pose& pose) { return Describe(pose); }

Pose Transform(const Pose& pose, double angle_deg, double scale, double tx,
               double tz) {
  const double t = angle_deg * M_PI / 180;
  Pose out(pose.size());
  for (std::size_t i = 0; i < pose.size(); i += 3) {
    const double x = pose[i], y = pose[i + 1], z = pose[i + 2];
    out[i] = scale * (x * std::cos(t) + z * std::sin(t)) + tx;
    out[i + 1] = scale * y;
    out[i + 2] = scale * (-x * std::sin(t) + z * std::cos(t)) + tz;
  }
  return out;
}

TEST(Descriptor, V1HasFixedLength) {
  EXPECT_EQ(kDescriptorV1Dim, 51);
  EXPECT_EQ(Describe(BasePose(1)).size(), 51u);
}

TEST(Descriptor, V1InvariantToTranslationRotationAndScale) {
  const Pose pose = BasePose(2);
  const std::vector<float> d = Describe(pose);
  EXPECT_LT(DescriptorDistance(d, Describe(Transform(pose, 0, 1, 300, 0))),
            1e-5);
  EXPECT_LT(DescriptorDistance(d, Describe(Transform(pose, 0, 1, -300, 300))),
            1e-5);
  EXPECT_LT(DescriptorDistance(d, Describe(Transform(pose, 90, 1, 0, 0))),
            1e-5);
  EXPECT_LT(DescriptorDistance(d, Describe(Transform(pose, -137, 1, 40, 9))),
            1e-5);
  EXPECT_LT(DescriptorDistance(d, Describe(Transform(pose, 0, 1.1, 0, 0))),
            1e-5);
  EXPECT_LT(DescriptorDistance(d, Describe(Transform(pose, 33, 1.1, 300, -50))),
            1e-5);
}

TEST(Descriptor, V1InvariantToUnit) {
  const Pose cm = BasePose(3);
  Pose m = cm;
  for (double& v : m) v /= 100;
  EXPECT_LT(DescriptorDistance(Describe(cm), Describe(m, Unit::kMetre)), 1e-5);
  // A take-wide size in metres gives the same result for both units.
  EXPECT_LT(DescriptorDistance(Describe(cm, Unit::kCentimetre, UpAxis::kY, 4.5),
                               Describe(m, Unit::kMetre, UpAxis::kY, 4.5)),
            1e-5);
}

TEST(Descriptor, V1ZUpEqualsYUp) {
  const Pose y_up = BasePose(4);
  Pose z_up(y_up.size());
  for (std::size_t i = 0; i < y_up.size(); i += 3) {
    z_up[i] = y_up[i];
    z_up[i + 1] = -y_up[i + 2];
    z_up[i + 2] = y_up[i + 1];
  }
  EXPECT_LT(DescriptorDistance(Describe(y_up),
                               Describe(z_up, Unit::kCentimetre, UpAxis::kZ)),
            1e-5);
  // A z-up pose read as y-up is a different (lying) pose.
  EXPECT_GT(DescriptorDistance(Describe(y_up), Describe(z_up)), 0.05);
}

TEST(Descriptor, V1CanonicalFrame) {
  const std::vector<float> d = Describe(Transform(BasePose(5), 71, 1, 0, 0));
  auto at = [&](J j, int axis) {
    return d[(static_cast<int>(j) - 1) * 3 + axis];
  };
  EXPECT_GT(at(J::kRightHip, 0), at(J::kLeftHip, 0));
  EXPECT_GT(at(J::kRightShoulder, 0), at(J::kLeftShoulder, 0));
  EXPECT_GT(at(J::kHead, 1), 0.05);  // up is +y
  EXPECT_LT(at(J::kLeftAnkle, 1), -0.1);
  // Dimensionless: pelvis-to-head ~65 cm over a ~4 m bone sum.
  EXPECT_LT(at(J::kHead, 1), 0.3);
}

TEST(Descriptor, V1DifferentPosesAreFar) {
  EXPECT_GT(DescriptorDistance(Describe(BasePose(6, true)),
                               Describe(BasePose(6, false))),
            0.05);
  // Noise alone is small compared with that.
  EXPECT_LT(DescriptorDistance(Describe(BasePose(6)), Describe(BasePose(7))),
            0.05);
}

TEST(Descriptor, V1MirrorOfMirrorIsIdentity) {
  const std::vector<float> d = Describe(BasePose(8));
  const std::vector<float> m = MirrorDescriptorV1(d);
  EXPECT_GT(DescriptorDistance(d, m), 0.05);  // the pose is asymmetric
  EXPECT_EQ(MirrorDescriptorV1(m), d);
}

TEST(Descriptor, V1MirrorEqualsDescriptorOfMirroredMotion) {
  const Pose pose = BasePose(9);
  // Reflect world x and swap left/right point labels.
  Pose mirrored(pose.size());
  const std::vector<std::string>& n = Names();
  for (std::size_t p = 0; p < n.size(); ++p) {
    std::string other = n[p];
    if (other.rfind("Left", 0) == 0)
      other = "Right" + other.substr(4);
    else if (other.rfind("Right", 0) == 0)
      other = "Left" + other.substr(5);
    std::size_t q = 0;
    while (n[q] != other) ++q;
    mirrored[q * 3] = -pose[p * 3];
    mirrored[q * 3 + 1] = pose[p * 3 + 1];
    mirrored[q * 3 + 2] = pose[p * 3 + 2];
  }
  EXPECT_LT(DescriptorDistance(MirrorDescriptorV1(Describe(pose)),
                               Describe(mirrored)),
            1e-5);
}

TEST(Descriptor, V1MissingPointIsAnErrorNamingTheJoint) {
  const Pose pose = BasePose(10);
  std::vector<std::uint8_t> present(Names().size(), 1);
  present[7] = 0;  // LeftHand
  Result<std::vector<float>> d =
      ComputeDescriptorV1(pose.data(), Names().size(), present.data(), Map(),
                          Unit::kCentimetre, UpAxis::kY, 0);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("l_wrist"), std::string::npos)
      << d.status().message();
  // A map that does not fit the frame.
  Result<std::vector<float>> e = ComputeDescriptorV1(
      pose.data(), 5, nullptr, Map(), Unit::kCentimetre, UpAxis::kY, 0);
  EXPECT_FALSE(e.ok());
}

TEST(Descriptor, V1WeightedAndEstimatedJoints) {
  // head = (4 * Neck - Spine1) / 3 written as SkeletonMap multiplicities
  // {Neck x4, -1-Spine1}: the same descriptor as a plain map whose Head point
  // sits at that position.
  const Pose pose = BasePose(11);
  SkeletonMap estimated = Map();
  const int neck = 2, spine1 = 1, head = 3;
  estimated.points[static_cast<int>(J::kHead)] = {neck, neck, neck, neck,
                                                  -1 - spine1};
  Pose moved = pose;
  for (int a = 0; a < 3; ++a)
    moved[head * 3 + a] = (4 * pose[neck * 3 + a] - pose[spine1 * 3 + a]) / 3;
  EXPECT_LT(
      DescriptorDistance(Describe(moved),
                         [&] {
                           Result<std::vector<float>> d = ComputeDescriptorV1(
                               pose.data(), Names().size(), nullptr, estimated,
                               Unit::kCentimetre, UpAxis::kY, 0);
                           EXPECT_TRUE(d.ok()) << d.status().message();
                           return d.ok() ? *d : std::vector<float>();
                         }()),
      1e-5);
  // An estimate needs all its points; a plain centroid uses those present.
  std::vector<std::uint8_t> present(Names().size(), 1);
  present[spine1] = 0;
  SkeletonMap chest_from_two = estimated;
  chest_from_two.points[static_cast<int>(J::kChest)] = {spine1, neck};
  Result<std::vector<float>> missing =
      ComputeDescriptorV1(pose.data(), Names().size(), present.data(),
                          chest_from_two, Unit::kCentimetre, UpAxis::kY, 0);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("head (estimated"),
            std::string::npos)
      << missing.status().message();
  chest_from_two.points[static_cast<int>(J::kHead)] = {head};
  EXPECT_TRUE(ComputeDescriptorV1(pose.data(), Names().size(), present.data(),
                                  chest_from_two, Unit::kCentimetre, UpAxis::kY,
                                  0)
                  .ok());
  // Describe shows the weights.
  const std::string d = estimated.Describe(Names());
  EXPECT_NE(d.find("head=(4*Neck-Spine1)/3[estimated]"), std::string::npos)
      << d;
  EXPECT_NE(d.find("pelvis=Hips chest=Spine1 neck=Neck "), std::string::npos)
      << d;
}

TEST(Descriptor, V1MotionHelpersUseTheTakeWideSize) {
  Motion m;
  m.format = "bvh";
  m.fps = 30;
  m.point_names = Names();
  m.unit = Unit::kCentimetre;
  m.up = UpAxis::kY;
  for (int f = 0; f < 9; ++f) {
    const Pose p = Transform(BasePose(20 + f), f * 40, 1, f * 10, 0);
    m.positions.insert(m.positions.end(), p.begin(), p.end());
  }
  m.frame_count = 9;
  Result<double> size = TakeBodySize(m, Map());
  ASSERT_TRUE(size.ok()) << size.status().message();
  EXPECT_GT(*size, 3.0);
  EXPECT_LT(*size, 5.0);
  Result<double> f0 =
      FrameBodySize(m.frame(0), m.point_count(), nullptr, Map(), m.unit);
  ASSERT_TRUE(f0.ok());
  EXPECT_NEAR(*f0, *size, 0.2);
  Result<std::vector<float>> d = FrameDescriptorV1(m, Map(), 4, *size);
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_EQ(d->size(), 51u);
  Result<std::vector<float>> bad = FrameDescriptorV1(m, Map(), 9, *size);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("frame 9"), std::string::npos);
}

}  // namespace
}  // namespace kinesphere

namespace kinesphere {
namespace {

Pose FaceTheViewer(const Pose& pose) {
  Result<std::array<double, 2>> r =
      FrontViewRotation(pose.data(), Names().size(), nullptr, Map());
  EXPECT_TRUE(r.ok()) << r.status().message();
  const auto [c, s] = r.ok() ? *r : std::array<double, 2>{1, 0};
  Pose out(pose.size());
  for (std::size_t i = 0; i < pose.size(); i += 3) {
    out[i] = pose[i] * c + pose[i + 2] * s;
    out[i + 1] = pose[i + 1];
    out[i + 2] = -pose[i] * s + pose[i + 2] * c;
  }
  return out;
}

TEST(Descriptor, FrontViewRotationTurnsThePerformerToTheViewer) {
  const Pose pose = BasePose(7);
  const Pose front = FaceTheViewer(pose);
  // Facing the viewer: the performer's left is on the viewer's right (+x).
  EXPECT_GT(front[3 * 5], front[3 * 9]);    // LeftArm right of RightArm
  EXPECT_GT(front[3 * 12], front[3 * 16]);  // LeftUpLeg right of RightUpLeg
  // Toes point toward the viewer (+z) relative to the ankles.
  EXPECT_GT(front[3 * 15 + 2], front[3 * 14 + 2]);
  for (double angle : {90.0, -137.0, 180.0}) {
    const Pose turned = FaceTheViewer(Transform(pose, angle, 1, 0, 0));
    for (std::size_t i = 0; i < pose.size(); ++i)
      EXPECT_NEAR(turned[i], front[i], 1e-9) << "angle " << angle;
  }
}

TEST(Descriptor, CanonicalJointPositionsAreTheMappedPoints) {
  const Pose pose = BasePose(8);
  auto joints = CanonicalJointPositions(pose.data(), Names().size(), nullptr,
                                        Map(), Unit::kCentimetre);
  ASSERT_TRUE(joints.ok()) << joints.status().message();
  const auto& pelvis = (*joints)[static_cast<int>(J::kPelvis)];
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(pelvis[a], pose[a] / 100, 1e-12);
  const auto& head = (*joints)[static_cast<int>(J::kHead)];
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(head[a], pose[9 + a] / 100, 1e-12);
}

}  // namespace
}  // namespace kinesphere

// Version 2.
namespace kinesphere {
namespace {

std::vector<float> Pose2(const Pose& pose, Unit unit = Unit::kCentimetre,
                         UpAxis up = UpAxis::kY) {
  Result<std::vector<float>> d =
      PoseDescriptor(pose.data(), Names().size(), nullptr, Map(), unit, up);
  EXPECT_TRUE(d.ok()) << d.status().message();
  return d.ok() ? *d : std::vector<float>();
}

// A take of `frames` frames at `fps`: the base pose with the left arm
// swinging, turned and moved a little every frame.
Motion SwingTake(int frames, double fps) {
  Motion m;
  m.format = "bvh";
  m.fps = fps;
  m.point_names = Names();
  m.unit = Unit::kCentimetre;
  m.up = UpAxis::kY;
  for (int f = 0; f < frames; ++f) {
    Pose p = BasePose(1);
    const double a = std::sin(f * 0.3);
    p[7 * 3 + 1] += 40 * a;  // LeftHand up and down
    p[6 * 3 + 1] += 20 * a;  // LeftForeArm
    p = Transform(p, f * 2.0, 1, f * 1.5, 0);
    m.positions.insert(m.positions.end(), p.begin(), p.end());
  }
  m.frame_count = frames;
  return m;
}

TEST(Descriptor, Version3HasFixedLengths) {
  EXPECT_EQ(kDescriptorVersion, 3);
  EXPECT_EQ(kPoseDim, 51);
  EXPECT_EQ(kDescriptorDim, 153);
  EXPECT_EQ(Pose2(BasePose(1)).size(), 51u);
  Result<std::vector<float>> d = FrameDescriptor(SwingTake(60, 30), Map(), 30);
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_EQ(d->size(), 153u);
}

TEST(Descriptor, BonesAreWeightedUnitVectors) {
  const std::vector<float> d = Pose2(BasePose(2));
  for (int b = 0; b < kBoneCount; ++b) {
    const double len =
        std::sqrt(d[3 * b] * d[3 * b] + d[3 * b + 1] * d[3 * b + 1] +
                  d[3 * b + 2] * d[3 * b + 2]);
    EXPECT_NEAR(len, b < 3 ? kTrunkBoneWeight : 1.0, 1e-5) << "bone " << b;
  }
  // The neck-head bone points up (+y), pelvis-right hip along +x.
  EXPECT_GT(d[2 * 3 + 1], 0.4);
  EXPECT_GT(d[13 * 3 + 0], 0.5);
}

TEST(Descriptor, Version2InvariantToPlaceHeadingScaleUnitAndUpAxis) {
  const Pose pose = BasePose(3);
  const std::vector<float> d = Pose2(pose);
  EXPECT_LT(DescriptorDistance(d, Pose2(Transform(pose, 0, 1, 300, -40))),
            1e-5);
  EXPECT_LT(DescriptorDistance(d, Pose2(Transform(pose, 90, 1, 0, 0))), 1e-5);
  EXPECT_LT(DescriptorDistance(d, Pose2(Transform(pose, -137, 1.1, 40, 9))),
            1e-5);
  Pose m = pose;
  for (double& v : m) v /= 100;
  EXPECT_LT(DescriptorDistance(d, Pose2(m, Unit::kMetre)), 1e-5);
  Pose z_up(pose.size());
  for (std::size_t i = 0; i < pose.size(); i += 3) {
    z_up[i] = pose[i];
    z_up[i + 1] = -pose[i + 2];
    z_up[i + 2] = pose[i + 1];
  }
  EXPECT_LT(DescriptorDistance(d, Pose2(z_up, Unit::kCentimetre, UpAxis::kZ)),
            1e-5);
  EXPECT_GT(DescriptorDistance(d, Pose2(z_up)), 0.5);  // lying down
}

// Limb lengths do not change bone directions: the same pose with longer
// legs and shorter arms has the same descriptor.
TEST(Descriptor, Version2InvariantToLimbProportions) {
  const Pose pose = BasePose(4);
  Pose other = pose;
  auto scale_chain = [&](const std::vector<int>& chain, double s) {
    // Each point of the chain keeps its parent's offset times s.
    Pose out = other;
    for (std::size_t i = 1; i < chain.size(); ++i)
      for (int a = 0; a < 3; ++a)
        out[chain[i] * 3 + a] =
            out[chain[i - 1] * 3 + a] +
            s * (other[chain[i] * 3 + a] - other[chain[i - 1] * 3 + a]);
    other = out;
  };
  scale_chain({12, 13, 14, 15}, 1.15);  // left leg
  scale_chain({16, 17, 18, 19}, 1.15);
  scale_chain({5, 6, 7}, 0.9);  // left arm from the shoulder
  scale_chain({9, 10, 11}, 0.9);
  EXPECT_GT(DescriptorDistance(DescribeV1Like(pose), DescribeV1Like(other)),
            0.01);
  EXPECT_LT(DescriptorDistance(Pose2(pose), Pose2(other)), 1e-5);
}

TEST(Descriptor, DifferentPosesAreFarNoiseIsNear) {
  EXPECT_GT(
      DescriptorDistance(Pose2(BasePose(6, true)), Pose2(BasePose(6, false))),
      1.0);
  // Half a centimetre of noise on every joint turns the short bones (hip,
  // neck: about 10 cm) by a few degrees.
  EXPECT_LT(DescriptorDistance(Pose2(BasePose(6, true, 0.5)),
                               Pose2(BasePose(7, true, 0.5))),
            0.35);
}

TEST(Descriptor, SinglePoseOfTheContextIsThePoseAlone) {
  const Motion m = SwingTake(90, 30);
  for (int f : {0, 20, 45, 89}) {
    Result<std::vector<float>> d = FrameDescriptor(m, Map(), f);
    ASSERT_TRUE(d.ok()) << d.status().message();
    const std::vector<float> single = SinglePoseOf(*d);
    Result<std::vector<float>> alone = PoseDescriptor(
        m.frame(f), m.point_count(), nullptr, Map(), m.unit, m.up);
    ASSERT_TRUE(alone.ok());
    EXPECT_LT(DescriptorDistance(single, *alone), 1e-5) << "frame " << f;
  }
}

// The context is 0.7 s either side at any frame rate, clamped at the ends.
TEST(Descriptor, ContextIsClampedAtTheEndsAndScaledToTheFrameRate) {
  const Motion m = SwingTake(90, 30);
  Result<std::vector<float>> first = FrameDescriptor(m, Map(), 0);
  ASSERT_TRUE(first.ok());
  // Frame 0's "before" is frame 0 itself.
  for (int a = 0; a < kPoseDim; ++a)
    EXPECT_FLOAT_EQ((*first)[a], (*first)[kPoseDim + a]);
  // At 30 fps the context frames of 45 are 24 and 66: the descriptor of the
  // held-still pose differs from the swinging one.
  Result<std::vector<float>> mid = FrameDescriptor(m, Map(), 45);
  ASSERT_TRUE(mid.ok());
  Motion still = m;
  for (int f = 0; f < still.frame_count; ++f)
    std::copy(m.frame(45), m.frame(45) + m.point_count() * 3,
              still.positions.begin() + f * m.point_count() * 3);
  Result<std::vector<float>> held = FrameDescriptor(still, Map(), 45);
  ASSERT_TRUE(held.ok());
  EXPECT_GT(DescriptorDistance(*mid, *held), 0.05);
  // The same motion at 60 fps (every frame twice) gives the same descriptor
  // at the same moment.
  Motion fast = m;
  fast.fps = 60;
  fast.positions.clear();
  for (int f = 0; f < m.frame_count; ++f)
    for (int twice = 0; twice < 2; ++twice)
      fast.positions.insert(fast.positions.end(), m.frame(f),
                            m.frame(f) + m.point_count() * 3);
  fast.frame_count = 2 * m.frame_count;
  Result<std::vector<float>> d60 = FrameDescriptor(fast, Map(), 90);
  ASSERT_TRUE(d60.ok());
  EXPECT_LT(DescriptorDistance(*mid, *d60), 1e-5);
}

// A context frame with a marker missing is replaced by the nearest frame
// toward the key-frame that has every bone the key-frame has; a joint
// missing at the key-frame itself makes a partial descriptor (its bones
// 0), and too many missing an error naming the frame and the bones.
TEST(Descriptor, GapsInTheContextUseTheNearestMeasurableFrame) {
  Motion m = SwingTake(90, 30);
  const std::size_t P = m.point_count();
  m.present.assign(m.frame_count * P, 1);
  for (int f = 63; f <= 70; ++f) m.present[f * P + 7] = 0;  // LeftHand
  Result<std::vector<float>> gap = FrameDescriptor(m, Map(), 45);
  ASSERT_TRUE(gap.ok()) << gap.status().message();
  // Frame 66 is missing; 62 is the nearest measurable frame toward 45.
  Motion same = m;
  same.present.clear();
  std::copy(m.frame(62), m.frame(62) + P * 3,
            same.positions.begin() + 66 * P * 3);
  Result<std::vector<float>> expected = FrameDescriptor(same, Map(), 45);
  ASSERT_TRUE(expected.ok());
  EXPECT_LT(DescriptorDistance(*gap, *expected), 1e-6);
  Result<std::vector<float>> partial = FrameDescriptor(m, Map(), 66);
  ASSERT_TRUE(partial.ok()) << partial.status().message();
  const std::uint32_t mask = BoneMaskOf(partial->data(), partial->size());
  EXPECT_EQ(mask, kAllBones & ~(1u << 5)) << MissingBonesText(mask);
  EXPECT_EQ(MissingBonesText(mask), "l_elbow-l_wrist");
  // Both forearms and hands gone: 2 + 2 bones, with the head 5.
  for (int f = 63; f <= 70; ++f) m.present[f * P + 6] = 0;   // LeftForeArm
  for (int f = 63; f <= 70; ++f) m.present[f * P + 11] = 0;  // RightHand
  for (int f = 63; f <= 70; ++f) m.present[f * P + 10] = 0;  // RightForeArm
  ASSERT_TRUE(FrameDescriptor(m, Map(), 66).ok());
  for (int f = 63; f <= 70; ++f) m.present[f * P + 3] = 0;  // Head
  Result<std::vector<float>> bad = FrameDescriptor(m, Map(), 66);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("frame 66"), std::string::npos)
      << bad.status().message();
  EXPECT_NE(bad.status().message().find("neck-head"), std::string::npos)
      << bad.status().message();
}

// The distance over the bones both sides have is normalised to the whole
// body: a partial descriptor of a pose is as far from another pose as the
// whole one when the missing bone did not move, and 0 from itself.
TEST(Descriptor, PartialDistanceSharesTheWholeScale) {
  Pose a = BasePose(1), b = BasePose(1);
  b[5 * 3 + 1] += 10;  // LeftArm (the shoulder) moved: the upper bones turn
  b[6 * 3 + 1] += 10;
  b[7 * 3 + 1] += 10;
  std::vector<std::uint8_t> present(Names().size(), 1);
  const auto pose = [&](const Pose& p, const std::uint8_t* pres) {
    return *PoseDescriptor(p.data(), Names().size(), pres, Map(),
                           Unit::kCentimetre, UpAxis::kY);
  };
  const std::vector<float> wa = pose(a, nullptr), wb = pose(b, nullptr);
  present[19] = 0;  // RightToeBase: r_ankle-r_toe gone, unmoved anyway
  const std::vector<float> pb = pose(b, present.data());
  EXPECT_EQ(BoneMaskOf(pb.data(), pb.size()), kAllBones & ~(1u << 16));
  const double whole = DescriptorDistance(wa, wb);
  ASSERT_GT(whole, 0.1);
  // Over 16 bones of weight 13.75 of 14.75: the same squared sum, scaled.
  EXPECT_NEAR(DescriptorDistance(wa, pb), whole * std::sqrt(14.75 / 13.75),
              1e-5);
  EXPECT_NEAR(DescriptorDistance(pb, pb), 0.0, 1e-9);
  EXPECT_NEAR(DescriptorDistance(pose(a, present.data()), pb),
              DescriptorDistance(wa, pb), 1e-5);
  // Whole pairs: exactly the plain L2 distance.
  double s = 0;
  for (std::size_t i = 0; i < wa.size(); ++i) {
    const double d = static_cast<double>(wa[i]) - wb[i];
    s += d * d;
  }
  EXPECT_EQ(MaskedDistance(wa.data(), wb.data(), wa.size()), std::sqrt(s));
}

// BridgeGaps fills short gaps linearly, leaves longer ones and those at the
// ends, and the limit follows the frame rate.
TEST(Descriptor, BridgeGapsFillsShortGapsOnly) {
  EXPECT_EQ(MaxBridgedGap(120), 12);
  EXPECT_EQ(MaxBridgedGap(30), 3);
  EXPECT_EQ(MaxBridgedGap(10), kMinBridgedGapFrames);
  Motion m = SwingTake(90, 30);
  const std::size_t P = m.point_count();
  m.present.assign(m.frame_count * P, 1);
  for (int f = 40; f <= 42; ++f) m.present[f * P + 7] = 0;  // 3 frames
  for (int f = 60; f <= 63; ++f) m.present[f * P + 7] = 0;  // 4 frames
  for (int f = 0; f <= 1; ++f) m.present[f * P + 3] = 0;    // at the start
  int bridged = 0;
  const Motion b = BridgeGaps(m, 3, &bridged);
  EXPECT_EQ(bridged, 1);
  EXPECT_TRUE(b.is_present(41, 7));
  EXPECT_FALSE(b.is_present(61, 7));
  EXPECT_FALSE(b.is_present(0, 3));
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(b.frame(41)[7 * 3 + a],
                0.5 * (m.frame(39)[7 * 3 + a] + m.frame(43)[7 * 3 + a]), 1e-9);
  EXPECT_EQ(m.frame(61)[7 * 3], b.frame(61)[7 * 3]);
}

TEST(Descriptor, Version2MirrorEqualsTheMirroredMotion) {
  const Pose pose = BasePose(9);
  Pose mirrored(pose.size());
  const std::vector<std::string>& n = Names();
  for (std::size_t p = 0; p < n.size(); ++p) {
    std::string other = n[p];
    if (other.rfind("Left", 0) == 0)
      other = "Right" + other.substr(4);
    else if (other.rfind("Right", 0) == 0)
      other = "Left" + other.substr(5);
    std::size_t q = 0;
    while (n[q] != other) ++q;
    mirrored[q * 3] = -pose[p * 3];
    mirrored[q * 3 + 1] = pose[p * 3 + 1];
    mirrored[q * 3 + 2] = pose[p * 3 + 2];
  }
  const std::vector<float> d = Pose2(pose);
  EXPECT_GT(DescriptorDistance(d, MirrorDescriptor(d)), 0.5);
  EXPECT_EQ(MirrorDescriptor(MirrorDescriptor(d)), d);
  EXPECT_LT(DescriptorDistance(MirrorDescriptor(d), Pose2(mirrored)), 1e-5);
  // The context form mirrors each of its three parts.
  Result<std::vector<float>> c = FrameDescriptor(SwingTake(60, 30), Map(), 30);
  ASSERT_TRUE(c.ok());
  const std::vector<float> mc = MirrorDescriptor(*c);
  EXPECT_EQ(MirrorDescriptor(mc), *c);
  EXPECT_LT(
      DescriptorDistance(SinglePoseOf(mc), MirrorDescriptor(SinglePoseOf(*c))),
      1e-5);
}

}  // namespace
}  // namespace kinesphere
