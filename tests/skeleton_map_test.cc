// MapSkeleton over the skeletons in ../shared/mocap and synthetic marker sets.
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "kinesphere/descriptor.h"
#include "test_support.h"

namespace kinesphere {
namespace {

using J = CanonicalJoint;

// The ROOT/JOINT names of a BVH file in hierarchy order, with End Sites named
// "<parent joint>/End" after their parent, as the Motion readers name them.
std::vector<std::string> BvhPointNames(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> names;
  std::vector<std::string> stack;  // open joints; "" for an End Site
  std::string last;                // the last declared joint or end
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::string word;
    if (!(ss >> word)) continue;
    if (word == "MOTION") break;
    if (word == "ROOT" || word == "JOINT") {
      std::string name;
      ss >> name;
      names.push_back(name);
      last = name;
    } else if (word == "End") {
      const std::string parent = stack.empty() ? "" : stack.back();
      last = parent + "/End";
      names.push_back(last);
    } else if (word == "{") {
      stack.push_back(last);
    } else if (word == "}") {
      if (!stack.empty()) stack.pop_back();
    }
  }
  return names;
}

std::string Mapped(const SkeletonMap& map, const std::vector<std::string>& n,
                   J joint) {
  std::string out;
  for (int i : map.points[static_cast<int>(joint)]) {
    if (!out.empty()) out += '+';
    out += n[i];
  }
  return out;
}

TEST(SkeletonMap, EveryBvhSkeletonInSharedMocapMaps) {
  KINESPHERE_REQUIRE_SHARED_MOCAP(dir);
  int files = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir)) {
    if (entry.path().extension() != ".bvh") continue;
    ++files;
    const std::vector<std::string> names = BvhPointNames(entry.path());
    ASSERT_GE(names.size(), 18u) << entry.path();
    Result<SkeletonMap> map = MapSkeleton(names);
    ASSERT_TRUE(map.ok()) << entry.path() << ": " << map.status().message();
    EXPECT_EQ(map->source, SkeletonMap::Source::kSkeleton);
    // No End Site except as head / toe fallback; sides never cross.
    for (int j = 0; j < kCanonicalJointCount; ++j) {
      const J joint = static_cast<J>(j);
      for (int p : map->points[j]) {
        const std::string& n = names[p];
        if (n.size() > 4 && n.substr(n.size() - 4) == "/End") {
          EXPECT_TRUE(joint == J::kLeftToe || joint == J::kRightToe ||
                      joint == J::kHead)
              << entry.path() << ": " << CanonicalJointName(joint) << "=" << n;
        }
      }
    }
    EXPECT_NE(Mapped(*map, names, J::kLeftWrist),
              Mapped(*map, names, J::kRightWrist))
        << entry.path();
  }
  EXPECT_GE(files, 190);
}

struct Expectation {
  std::string file;
  std::map<J, std::string> joints;
};

TEST(SkeletonMap, RepresentativeSkeletonsMapToTheRightJoints) {
  KINESPHERE_REQUIRE_SHARED_MOCAP(dir);
  const std::vector<Expectation> cases = {
      {"assimp/01_01.bvh",  // CMU
       {{J::kPelvis, "Hips"},
        {J::kChest, "Spine1"},
        {J::kNeck, "Neck"},
        {J::kLeftShoulder, "LeftArm"},
        {J::kLeftElbow, "LeftForeArm"},
        {J::kLeftWrist, "LeftHand"},
        {J::kLeftHip, "LeftUpLeg"},
        {J::kLeftKnee, "LeftLeg"},
        {J::kLeftAnkle, "LeftFoot"},
        {J::kRightToe, "RightToeBase"}}},
      {"bandai1/dataset-1_bow_active_001.bvh",
       {{J::kPelvis, "Hips"},
        {J::kChest, "Chest"},
        {J::kLeftShoulder, "UpperArm_L"},
        {J::kRightElbow, "LowerArm_R"},
        {J::kLeftHip, "UpperLeg_L"},
        {J::kLeftToe, "Toes_L"}}},
      {"bvhpython/test_freebvh.bvh",  // Mixamo
       {{J::kPelvis, "mixamorig:Hips"},
        {J::kChest, "mixamorig:Spine2"},
        {J::kHead, "mixamorig:Head"},
        {J::kLeftShoulder, "mixamorig:LeftArm"},
        {J::kRightToe, "mixamorig:RightToeBase"}}},
      {"beemsoft/60_01_scaled.bvh",  // Second Life / Daz
       {{J::kPelvis, "hip"},
        {J::kChest, "chest"},
        {J::kLeftShoulder, "lShldr"},
        {J::kRightElbow, "rForeArm"},
        {J::kLeftHip, "lThigh"},
        {J::kLeftKnee, "lShin"},
        {J::kLeftAnkle, "lFoot"},
        {J::kLeftToe, "lFoot/End"}}},
      {"bvhmatlab/louise.bvh",  // OptiTrack Arena
       {{J::kLeftShoulder, "LeftShoulder"},
        {J::kLeftElbow, "LeftElbow"},
        {J::kLeftWrist, "LeftWrist"},
        {J::kLeftHip, "LeftHip"},
        {J::kLeftAnkle, "LeftAnkle"},
        {J::kLeftToe, "LeftAnkle/End"}}},
      {"pymo/AV_8Walk_Meredith_HVHA_Rep1.bvh",  // no neck joint
       {{J::kNeck, "LeftShoulder+RightShoulder"},
        {J::kChest, "Spine"},
        {J::kLeftShoulder, "LeftArm"}}},
      {"beemsoft/Samy.bvh",
       {{J::kPelvis, "hips_JNT"},
        {J::kChest, "spine2_JNT"},
        {J::kLeftShoulder, "l_arm_JNT"},
        {J::kRightToe, "r_toebase_JNT"}}},
      {"assimp/Boxing_Toes.bvh",
       {{J::kChest, "Chest"},
        {J::kLeftShoulder, "LeftShoulder"},
        {J::kLeftToe, "LeftToes"}}},
      {"bvhpython/test_mocapbank.bvh",
       {{J::kChest, "Chest"},
        {J::kRightShoulder, "RightShoulder"},
        {J::kRightToe, "RightAnkle/End"}}},
  };
  for (const Expectation& c : cases) {
    const std::string path = dir + "/" + c.file;
    if (!std::filesystem::exists(path)) {
      ADD_FAILURE() << "missing " << path;
      continue;
    }
    const std::vector<std::string> names = BvhPointNames(path);
    Result<SkeletonMap> map = MapSkeleton(names);
    ASSERT_TRUE(map.ok()) << c.file << ": " << map.status().message();
    for (const auto& [joint, expected] : c.joints) {
      EXPECT_EQ(Mapped(*map, names, joint), expected)
          << c.file << " " << CanonicalJointName(joint) << "\n"
          << map->Describe(names);
    }
  }
}

TEST(SkeletonMap, NameConventionsWithoutSharedData) {
  // Kinect-style suffixes, Bip01 tokens, dotted sides.
  const std::vector<std::string> kinect = {
      "SpineBase",  "SpineMid",  "Neck",      "Head",          "ShoulderLeft",
      "ElbowLeft",  "WristLeft", "HandLeft",  "ShoulderRight", "ElbowRight",
      "WristRight", "HandRight", "HipLeft",   "KneeLeft",      "AnkleLeft",
      "FootLeft",   "HipRight",  "KneeRight", "AnkleRight",    "FootRight"};
  Result<SkeletonMap> k = MapSkeleton(kinect);
  ASSERT_TRUE(k.ok()) << k.status().message();
  EXPECT_EQ(Mapped(*k, kinect, J::kPelvis), "SpineBase");
  EXPECT_EQ(Mapped(*k, kinect, J::kChest), "SpineMid");
  EXPECT_EQ(Mapped(*k, kinect, J::kLeftWrist), "WristLeft");
  EXPECT_EQ(Mapped(*k, kinect, J::kLeftToe), "FootLeft");
  EXPECT_EQ(Mapped(*k, kinect, J::kRightAnkle), "AnkleRight");

  const std::vector<std::string> blender = {
      "root",      "pelvis",      "spine.001", "chest",  "neck",
      "head",      "upper_arm.L", "forearm.L", "hand.L", "upper_arm.R",
      "forearm.R", "hand.R",      "thigh.L",   "shin.L", "foot.L",
      "toe.L",     "thigh.R",     "shin.R",    "foot.R", "toe.R"};
  Result<SkeletonMap> b = MapSkeleton(blender);
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_EQ(Mapped(*b, blender, J::kPelvis), "pelvis");
  EXPECT_EQ(Mapped(*b, blender, J::kLeftShoulder), "upper_arm.L");
  EXPECT_EQ(Mapped(*b, blender, J::kRightToe), "toe.R");
}

TEST(SkeletonMap, PlugInGaitMarkersWithSubjectPrefix) {
  std::vector<std::string> labels;
  for (const char* m :
       {"LFHD", "RFHD", "LBHD", "RBHD", "C7",   "T10",  "CLAV", "STRN", "RBAK",
        "LSHO", "LELB", "LWRA", "LWRB", "LFIN", "RSHO", "RELB", "RWRA", "RWRB",
        "RFIN", "LASI", "RASI", "LPSI", "RPSI", "LTHI", "LKNE", "LTIB", "LANK",
        "LHEE", "LTOE", "RTHI", "RKNE", "RTIB", "RANK", "RHEE", "RTOE"}) {
    labels.push_back(std::string("Subject01:") + m);
  }
  Result<SkeletonMap> map = MapSkeleton(labels);
  ASSERT_TRUE(map.ok()) << map.status().message();
  EXPECT_EQ(map->source, SkeletonMap::Source::kMarkers);
  EXPECT_EQ(map->points[static_cast<int>(J::kPelvis)].size(), 4u);
  EXPECT_EQ(map->points[static_cast<int>(J::kHead)].size(), 4u);
  EXPECT_EQ(Mapped(*map, labels, J::kLeftWrist),
            "Subject01:LWRA+Subject01:LWRB");
  EXPECT_EQ(Mapped(*map, labels, J::kRightKnee), "Subject01:RKNE");
  EXPECT_EQ(Mapped(*map, labels, J::kNeck), "Subject01:C7+Subject01:CLAV");
  EXPECT_EQ(Mapped(*map, labels, J::kLeftHip), "Subject01:LASI+Subject01:LPSI");
}

TEST(SkeletonMap, LowerBodyMarkerSetNamesTheMissingJoints) {
  // The Vicon 370 gait set of c3d.org sample 03: no head, neck or chest.
  const std::vector<std::string> labels = {
      "SACR", "LASI", "LTHI", "LKNE", "LTIB", "LANK", "LTOE",
      "RASI", "RTHI", "RKNE", "RTIB", "RANK", "RTOE", "LSHO",
      "LELB", "LWRI", "RSHO", "RELB", "RWRI"};
  Result<SkeletonMap> map = MapSkeleton(labels);
  ASSERT_FALSE(map.ok());
  EXPECT_EQ(map.status().code(), Status::Code::kInvalidArgument);
  const std::string& msg = map.status().message();
  EXPECT_NE(msg.find("no markers for chest, neck, head"), std::string::npos)
      << msg;
}

TEST(SkeletonMap, FailureListsMissingCanonicalJoints) {
  Result<SkeletonMap> map = MapSkeleton({"Hips", "Spine", "Head", "Neck"});
  ASSERT_FALSE(map.ok());
  const std::string& msg = map.status().message();
  EXPECT_NE(msg.find("l_shoulder"), std::string::npos) << msg;
  EXPECT_NE(msg.find("r_toe"), std::string::npos) << msg;
  EXPECT_EQ(msg.find("pelvis"), std::string::npos) << msg;
  EXPECT_FALSE(MapSkeleton({}).ok());
  EXPECT_FALSE(MapSkeleton({"Channel101", "Channel102"}).ok());
}

TEST(SkeletonMap, JointNamesAndMirror) {
  EXPECT_EQ(CanonicalJointName(J::kLeftShoulder), "l_shoulder");
  EXPECT_EQ(CanonicalJointName(J::kRightToe), "r_toe");
  for (int j = 0; j < kCanonicalJointCount; ++j) {
    const J joint = static_cast<J>(j);
    EXPECT_EQ(MirrorJoint(MirrorJoint(joint)), joint);
  }
  EXPECT_EQ(MirrorJoint(J::kLeftKnee), J::kRightKnee);
  EXPECT_EQ(MirrorJoint(J::kNeck), J::kNeck);
  EXPECT_EQ(CanonicalBones().size(), 17u);
}

}  // namespace
}  // namespace kinesphere
