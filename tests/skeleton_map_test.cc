// MapSkeleton over the skeletons and marker files in ../shared/mocap and
// synthetic marker sets.
#include <array>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "kinesphere/descriptor.h"
#include "kinesphere/read.h"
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

TEST(SkeletonMap, LowerBodyAndArmsSetDerivesNeckChestAndEstimatesHead) {
  // The Vicon 370 gait set of c3d.org sample 03: no head, neck or chest.
  const std::vector<std::string> labels = {
      "SACR", "LASI", "LTHI", "LKNE", "LTIB", "LANK", "LTOE",
      "RASI", "RTHI", "RKNE", "RTIB", "RANK", "RTOE", "LSHO",
      "LELB", "LWRI", "RSHO", "RELB", "RWRI"};
  Result<SkeletonMap> map = MapSkeleton(labels);
  ASSERT_TRUE(map.ok()) << map.status().message();
  EXPECT_EQ(map->source, SkeletonMap::Source::kMarkers);
  EXPECT_EQ(Mapped(*map, labels, J::kPelvis), "LASI+RASI+SACR");
  EXPECT_EQ(Mapped(*map, labels, J::kNeck), "LSHO+RSHO");
  EXPECT_EQ(Mapped(*map, labels, J::kLeftHip), "LASI+SACR");
  EXPECT_EQ(Mapped(*map, labels, J::kLeftWrist), "LWRI");
  const std::string d = map->Describe(labels);
  EXPECT_NE(d.find("chest=(3*LSHO+3*RSHO+2*LASI+2*RASI+2*SACR)/12 "),
            std::string::npos)
      << d;
  EXPECT_NE(d.find("head=(6*LSHO+6*RSHO-LASI-RASI-SACR)/9[estimated] "),
            std::string::npos)
      << d;
  EXPECT_EQ(d.find("[estimated]", d.find("[estimated]") + 1), std::string::npos)
      << d;
  // DescribeJoint is one joint's part of Describe.
  EXPECT_EQ(map->DescribeJoint(J::kHead, labels),
            "(6*LSHO+6*RSHO-LASI-RASI-SACR)/9[estimated]");
  EXPECT_EQ(map->DescribeJoint(J::kPelvis, labels), "LASI+RASI+SACR");
  std::string joined;
  for (int j = 0; j < kCanonicalJointCount; ++j) {
    const auto joint = static_cast<J>(j);
    joined += (j ? " " : "") + std::string(CanonicalJointName(joint)) + "=" +
              map->DescribeJoint(joint, labels);
  }
  EXPECT_EQ(joined, d);

  // The estimate: a third of the trunk above the neck; the chest halfway.
  std::vector<double> frame(labels.size() * 3, 0.0);
  auto put = [&](const std::string& label, double x, double y, double z) {
    for (std::size_t i = 0; i < labels.size(); ++i) {
      if (labels[i] == label) {
        frame[i * 3] = x;
        frame[i * 3 + 1] = y;
        frame[i * 3 + 2] = z;
      }
    }
  };
  put("LASI", 12, 100, 10);
  put("RASI", -12, 100, 10);
  put("SACR", 0, 100, -20);  // pelvis (0, 100, 0)
  put("LSHO", 20, 145, 0);
  put("RSHO", -20, 145, 0);  // neck (0, 145, 0)
  const SkeletonMap& m = *map;
  auto joint = [&](J j) {
    std::vector<double> sum(3, 0.0);
    int n = 0;
    for (int e : m.points[static_cast<int>(j)]) {
      const int i = e >= 0 ? e : -1 - e;
      const int w = e >= 0 ? 1 : -1;
      for (int a = 0; a < 3; ++a) sum[a] += w * frame[i * 3 + a];
      n += w;
    }
    for (double& v : sum) v /= n;
    return sum;
  };
  EXPECT_NEAR(joint(J::kHead)[1], 145 + 45.0 / 3, 1e-9);
  EXPECT_NEAR(joint(J::kHead)[0], 0, 1e-9);
  EXPECT_NEAR(joint(J::kHead)[2], 0, 1e-9);
  EXPECT_NEAR(joint(J::kChest)[1], 122.5, 1e-9);
}

TEST(SkeletonMap, DuplicateLabelsJoinTheirGroup) {
  // Motion Analysis (c3d.org sample 06): "#2" marks labels the reader made
  // unique; they are more markers of the same group.
  const std::vector<std::string> labels = {
      "RSHO",   "RHIP", "RTHI",   "RTHI#2", "RSHA",  "RHEE",   "RTOE",
      "VSAC",   "LSHO", "LHIP",   "LTHI",   "LSHA",  "LHEE",   "LTOE",
      "RELB",   "RWRI", "LELB",   "LWRI",   "RKNE",  "RKNE#2", "RANK",
      "RANK#2", "LKNE", "LKNE#2", "LANK",   "LANK#2"};
  Result<SkeletonMap> map = MapSkeleton(labels);
  ASSERT_TRUE(map.ok()) << map.status().message();
  EXPECT_EQ(Mapped(*map, labels, J::kRightKnee), "RKNE+RKNE#2");
  EXPECT_EQ(Mapped(*map, labels, J::kLeftAnkle), "LANK+LANK#2");
  EXPECT_EQ(Mapped(*map, labels, J::kPelvis), "LHIP+RHIP");
  EXPECT_EQ(Mapped(*map, labels, J::kLeftHip), "LHIP");
  EXPECT_NE(map->Describe(labels).find("[estimated]"), std::string::npos);
  // Prefixed duplicates too.
  std::vector<std::string> prefixed;
  for (const std::string& l : labels) prefixed.push_back("Actor 1:" + l);
  Result<SkeletonMap> p = MapSkeleton(prefixed);
  ASSERT_TRUE(p.ok()) << p.status().message();
  EXPECT_EQ(Mapped(*p, prefixed, J::kRightKnee), "Actor 1:RKNE+Actor 1:RKNE#2");
}

TEST(SkeletonMap, SideSuffixesAndSetsWithoutFullBody) {
  // Side suffixes read as prefixes ("ASISl" = LASIS, "KNE_R" = RKNE).
  const std::vector<std::string> suffixed = {
      "ASI_L", "ASI_R", "SACR",  "KNE_L", "KNE_R", "ANK_L", "ANK_R",
      "TOE_L", "TOE_R", "SHO_L", "SHO_R", "ELB_L", "ELB_R", "WRI_L",
      "WRI_R", "C7",    "CLAV",  "LFHD",  "RFHD",  "T10"};
  Result<SkeletonMap> s = MapSkeleton(suffixed);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(Mapped(*s, suffixed, J::kLeftKnee), "KNE_L");
  EXPECT_EQ(Mapped(*s, suffixed, J::kRightShoulder), "SHO_R");
  EXPECT_EQ(Mapped(*s, suffixed, J::kHead), "LFHD+RFHD");
  EXPECT_EQ(s->Describe(suffixed).find("estimated"), std::string::npos);

  // Plug-in Gait lower body alone: no arms, so no neck, chest or head either.
  const std::vector<std::string> legs = {"LASI", "RASI", "LPSI", "RPSI",
                                         "LKNE", "RKNE", "LANK", "RANK",
                                         "LTOE", "RTOE", "LHEE", "RHEE"};
  Result<SkeletonMap> l = MapSkeleton(legs);
  ASSERT_FALSE(l.ok());
  EXPECT_EQ(l.status().code(), Status::Code::kInvalidArgument);
  EXPECT_NE(l.status().message().find(
                "no markers for chest, neck, head, l_shoulder, l_elbow, "
                "l_wrist, r_shoulder, r_elbow, r_wrist (as markers"),
            std::string::npos)
      << l.status().message();
  // A cluster set (c3d.org sample 01) matches nothing.
  Result<SkeletonMap> c =
      MapSkeleton({"RFT1", "RFT2", "RSK1", "RTH1", "PV1", "PV2"});
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("l_shoulder"), std::string::npos);
}

// The position of canonical joint `j` in frame `f` (file units and axes), or
// nothing when one of its points is missing.
std::optional<std::array<double, 3>> JointAt(const Motion& m,
                                             const SkeletonMap& map, int f,
                                             J j) {
  std::array<double, 3> sum = {0, 0, 0};
  int n = 0;
  for (int e : map.points[static_cast<int>(j)]) {
    const int i = e >= 0 ? e : -1 - e;
    if (!m.is_present(f, static_cast<std::size_t>(i))) return std::nullopt;
    for (int a = 0; a < 3; ++a)
      sum[a] += (e >= 0 ? 1 : -1) * m.frame(f)[i * 3 + a];
    n += e >= 0 ? 1 : -1;
  }
  if (n <= 0) return std::nullopt;
  for (double& v : sum) v /= n;
  return sum;
}

TEST(SkeletonMap, RealMarkerFilesMapExactlyWhenTheyHoldABody) {
  KINESPHERE_REQUIRE_SHARED_MOCAP(dir);
  // File -> whether some frame has every canonical joint (descriptors).
  const std::map<std::string, bool> expected_maps = {
      {"ammr/2014001_C1_01.c3d", true},
      {"ammr/2014001_ST.c3d", true},
      // Its arm markers are labelled but empty in every frame.
      {"c3dio/sample_03/gait-raw.c3d", false},
      // Its knee and ankle markers are labelled but empty in every frame.
      {"c3dio/sample_06/MACsample.c3d", false},
      {"c3dio/sample_11/evart.c3d", true},
      {"c3dio/sample_34/Basketball.c3d", true},
      {"c3dio/sample_37/ART-Human_real.c3d", true},
  };
  const std::set<std::string> estimated_head = {
      "ammr/2014001_C1_01.c3d", "ammr/2014001_ST.c3d",
      "c3dio/sample_03/gait-raw.c3d", "c3dio/sample_06/MACsample.c3d",
      "c3dio/sample_11/evart.c3d"};
  int files = 0;
  std::set<std::string> mapped;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir)) {
    const std::string ext = entry.path().extension().string();
    if (ext != ".c3d" && ext != ".trc") continue;
    const std::string rel =
        std::filesystem::relative(entry.path(), dir).generic_string();
    Result<Motion> m = ReadMotion(entry.path().string());
    ASSERT_TRUE(m.ok()) << rel << ": " << m.status().message();
    ++files;
    Result<SkeletonMap> map = MapSkeleton(m->point_names);
    const auto want = expected_maps.find(rel);
    if (want == expected_maps.end()) {
      ASSERT_FALSE(map.ok())
          << rel << " maps: " << map->Describe(m->point_names);
      const std::string& msg = map.status().message();
      EXPECT_EQ(msg.rfind("cannot map the points onto the canonical body: ", 0),
                0u)
          << rel << ": " << msg;
      EXPECT_NE(msg.find("l_shoulder"), std::string::npos)
          << rel << ": " << msg;
      continue;
    }
    ASSERT_TRUE(map.ok()) << rel << ": " << map.status().message();
    mapped.insert(rel);
    EXPECT_EQ(map->source, SkeletonMap::Source::kMarkers) << rel;
    const std::string described = map->Describe(m->point_names);
    EXPECT_EQ(described.find("head=(") != std::string::npos &&
                  described.find("[estimated] l_shoulder") != std::string::npos,
              estimated_head.count(rel) == 1)
        << rel << ": " << described;
    EXPECT_EQ(TakeBodySize(*m, *map).ok(), want->second) << rel;

    const int up = m->up == UpAxis::kZ ? 2 : 1;
    // Frames spread over the take; each check runs where its joints are.
    int checked_full = 0, checked_legs = 0;
    for (int k = 0; k < 7; ++k) {
      const int f =
          static_cast<int>(static_cast<long long>(k) * m->frame_count / 7);
      auto at = [&](J j) { return JointAt(*m, *map, f, j); };
      const std::string where = rel + " frame " + std::to_string(f);
      const auto pelvis = at(J::kPelvis), head = at(J::kHead);
      const auto ls = at(J::kLeftShoulder), rs = at(J::kRightShoulder);
      const auto lh = at(J::kLeftHip), rh = at(J::kRightHip);
      if (pelvis && head && ls && rs && lh && rh) {
        ++checked_full;
        EXPECT_GT((*head)[up],
                  (*pelvis)[up] + 0.2 * ((*head)[up] - (*pelvis)[up]))
            << where;
        EXPECT_GT((*head)[up], (*ls)[up]) << where;
        EXPECT_GT((*head)[up], (*rs)[up]) << where;
        // The shoulders on opposite sides, the left one on the left hip's
        // side: left-right vectors of shoulders and hips agree on the floor.
        double dot = 0;
        for (int a = 0; a < 3; ++a) {
          if (a != up) dot += ((*ls)[a] - (*rs)[a]) * ((*lh)[a] - (*rh)[a]);
        }
        EXPECT_GT(dot, 0) << where;
      }
      for (const auto& [hip, knee, ankle] :
           {std::array<J, 3>{J::kLeftHip, J::kLeftKnee, J::kLeftAnkle},
            std::array<J, 3>{J::kRightHip, J::kRightKnee, J::kRightAnkle}}) {
        const auto h = at(hip), k = at(knee), a = at(ankle);
        if (h && k) EXPECT_GT((*h)[up], (*k)[up]) << where;
        if (k && a) EXPECT_GT((*k)[up], (*a)[up]) << where;
        if (h && a) {
          EXPECT_GT((*h)[up], (*a)[up]) << where;
          ++checked_legs;
        }
      }
    }
    if (want->second) EXPECT_GT(checked_full, 0) << rel;
    if (rel != "c3dio/sample_06/MACsample.c3d")
      EXPECT_GT(checked_legs, 0) << rel;
  }
  EXPECT_GE(files, 25);
  EXPECT_EQ(mapped.size(), expected_maps.size());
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
