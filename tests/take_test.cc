// Tests of BuildTake (src/take/take.cc) for marker takes with gaps: short
// gaps bridged for the descriptors only, partial descriptors for longer
// ones and for a marker the whole take lacks.
#include "kinesphere/take.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "kinesphere/descriptor.h"
#include "kinesphere/read.h"
#include "synth/synth.h"
#include "test_support.h"

namespace kinesphere {
namespace {

// A marker take of the synthetic dance (every limb moves), 120 fps.
Motion DanceMarkers(testing::TempDir& dir, std::uint32_t seed = 3) {
  synth::SynthOptions o;
  o.dance = true;
  o.fps = 120;
  o.frames = 960;
  o.seed = seed;
  testing::WriteFile(dir.file("dance.bvh"), synth::SynthesizeBvh(o));
  Result<Motion> bvh = ReadMotion(dir.file("dance.bvh"));
  EXPECT_TRUE(bvh.ok()) << bvh.status().message();
  return testing::MarkerTakeOf(*bvh);
}

int Label(const Motion& m, const std::string& name) {
  for (std::size_t p = 0; p < m.point_count(); ++p)
    if (m.point_names[p] == name) return static_cast<int>(p);
  return -1;
}

// Drops point p in frames [from, to].
void Drop(Motion* m, int p, int from, int to) {
  const std::size_t P = m->point_count();
  if (m->present.empty()) m->present.assign(m->frame_count * P, 1);
  for (int f = std::max(0, from); f <= std::min(to, m->frame_count - 1); ++f)
    m->present[f * P + p] = 0;
}

TEST(Take, AGapOfThreeFramesGivesTheDescriptorsOfNoGap) {
  testing::TempDir dir;
  const Motion m = DanceMarkers(dir);
  const IndexedTake whole = BuildTake(m, TakeOptions());
  ASSERT_GT(whole.keyframes.size(), 5u);
  // The left wrist marker drops out for 3 frames at every key-frame (and
  // the right knee's on the context frame 0.7 s before each).
  Motion gappy = m;
  const int wrist = Label(m, "LWRI"), knee = Label(m, "RKNE");
  for (const KeyframeRecord& k : whole.keyframes) {
    Drop(&gappy, wrist, k.frame - 1, k.frame + 1);
    Drop(&gappy, knee, k.frame - 85, k.frame - 83);
  }
  const IndexedTake bridged = BuildTake(gappy, TakeOptions());
  // The curve is of the points present: the gaps stay in it (and make
  // extrema of their own).
  EXPECT_GT(bridged.performance.frames_with_gaps, 0);
  double worst = 0;
  int compared = 0;
  for (const KeyframeRecord& a : whole.keyframes)
    for (const KeyframeRecord& b : bridged.keyframes) {
      if (a.frame != b.frame) continue;
      ASSERT_FALSE(b.descriptor.empty()) << "frame " << b.frame;
      EXPECT_EQ(b.bone_mask, kAllBones) << "frame " << b.frame;
      worst = std::max<double>(worst,
                               DescriptorDistance(a.descriptor, b.descriptor));
      ++compared;
    }
  EXPECT_GE(compared, 3);
  // And at every key-frame of the take without gaps, directly.
  const Motion filled = BridgeGaps(gappy, MaxBridgedGap(gappy.fps));
  Result<SkeletonMap> map = MapSkeleton(m.point_names);
  ASSERT_TRUE(map.ok());
  for (const KeyframeRecord& a : whole.keyframes) {
    Result<std::vector<float>> b = FrameDescriptor(filled, *map, a.frame);
    ASSERT_TRUE(b.ok()) << b.status().message();
    worst = std::max<double>(worst, DescriptorDistance(a.descriptor, *b));
  }
  // A linear bridge of 3 frames at 120 Hz: far below a degree of bone.
  EXPECT_LT(worst, 0.02);
}

TEST(Take, LongerGapsGivePartialDescriptorsNotNone) {
  testing::TempDir dir;
  const Motion m = DanceMarkers(dir);
  const IndexedTake whole = BuildTake(m, TakeOptions());
  Motion gappy = m;
  const int wrist = Label(m, "LWRI");
  for (const KeyframeRecord& k : whole.keyframes)
    Drop(&gappy, wrist, k.frame - 10, k.frame + 10);  // 21 frames > 12
  const IndexedTake t = BuildTake(gappy, TakeOptions());
  int partial = 0;
  for (const KeyframeRecord& k : t.keyframes) {
    if (k.descriptor.empty()) continue;
    if (k.bone_mask != kAllBones) {
      ++partial;
      EXPECT_EQ(MissingBonesText(k.bone_mask), "l_elbow-l_wrist");
      EXPECT_EQ(BoneMaskOf(k.descriptor.data(), k.descriptor.size()),
                k.bone_mask);
    }
  }
  EXPECT_GT(partial, 0);
  EXPECT_FALSE(t.performance.descriptor_note)
      << t.performance.descriptor_note.value_or("");
}

// A marker the take never has (its label absent): the map is partial, and
// every key-frame keeps a descriptor without that bone.
TEST(Take, AMarkerMissingForTheWholeTakeKeepsEveryDescriptor) {
  testing::TempDir dir;
  const Motion m = DanceMarkers(dir);
  Motion no_wrist = m;
  const int wrist = Label(m, "LWRI");
  Drop(&no_wrist, wrist, 0, m.frame_count - 1);
  Motion no_label = m;  // the label gone from the file
  no_label.point_names.erase(no_label.point_names.begin() + wrist);
  no_label.positions.clear();
  for (int f = 0; f < m.frame_count; ++f)
    for (std::size_t p = 0; p < m.point_count(); ++p)
      if (static_cast<int>(p) != wrist)
        no_label.positions.insert(no_label.positions.end(), m.frame(f) + 3 * p,
                                  m.frame(f) + 3 * p + 3);
  for (const Motion* g : {&no_wrist, &no_label}) {
    const IndexedTake t = BuildTake(*g, TakeOptions());
    ASSERT_FALSE(t.keyframes.empty());
    EXPECT_FALSE(t.performance.descriptor_note)
        << t.performance.descriptor_note.value_or("");
    for (const KeyframeRecord& k : t.keyframes) {
      ASSERT_FALSE(k.descriptor.empty()) << "frame " << k.frame;
      EXPECT_EQ(k.bone_mask, kAllBones & ~(1u << 5));
    }
  }
}

// A labelled marker take relabelled to ChannelNNN, with a map saying which
// channel is which, gives the original's descriptors (issue 22); the map's
// slips are warnings naming its lines.
TEST(Take, ChannelsAndAMarkerMapGiveTheLabelledDescriptors) {
  testing::TempDir dir;
  const Motion m = DanceMarkers(dir, 5);
  const IndexedTake labelled = BuildTake(m, TakeOptions());
  Motion channels = m;
  std::string csv = "label,joint,weight\n";
  for (std::size_t p = 0; p < m.point_count(); ++p) {
    char name[16];
    std::snprintf(name, sizeof name, "Channel%03zu", p + 1);
    channels.point_names[p] = name;
    Result<SkeletonMap> own = MapSkeleton(m.point_names);
    ASSERT_TRUE(own.ok());
    for (int j = 0; j < kCanonicalJointCount; ++j)
      if (own->points[j] == std::vector<int>{static_cast<int>(p)})
        csv += std::string(name) + "," +
               std::string(CanonicalJointName(static_cast<CanonicalJoint>(j))) +
               (p % 2 ? ",2\n" : "\n");  // one label a joint: any weight
  }
  csv += "Channel999,l_knee\nChannel001,elbow\n";
  EXPECT_FALSE(MapSkeleton(channels.point_names).ok());
  testing::WriteFile(dir.file("map.csv"), csv);
  TakeOptions o;
  ASSERT_TRUE(LoadMarkerMap(dir.file("map.csv"), &o).ok());
  const IndexedTake mapped = BuildTake(channels, o);
  ASSERT_EQ(mapped.keyframes.size(), labelled.keyframes.size());
  for (std::size_t i = 0; i < mapped.keyframes.size(); ++i) {
    ASSERT_FALSE(mapped.keyframes[i].descriptor.empty());
    EXPECT_LT(DescriptorDistance(mapped.keyframes[i].descriptor,
                                 labelled.keyframes[i].descriptor),
              1e-6);
  }
  EXPECT_EQ(mapped.performance.markers.rfind(dir.file("map.csv") + "#", 0), 0u);
  std::string warnings;
  for (const std::string& w : mapped.performance.warnings) warnings += w + "\n";
  EXPECT_NE(warnings.find("map.csv:20: no marker 'Channel999' in the file"),
            std::string::npos)
      << warnings;
  EXPECT_NE(warnings.find("map.csv:21: 'elbow' is not a canonical joint name"),
            std::string::npos)
      << warnings;
}

// c3dio/sample_03/gait-raw.c3d said only "no key-frame has every canonical
// joint present" (issue 22). Its six upper-body markers (LSHO, LELB, LWRI,
// RSHO, RELB, RWRI) are labelled but never present in its 142 frames: 9 of
// the 17 bones, a lower-body take, more than a partial descriptor may
// lack. The note now says which bones and how many.
TEST(Take, RegressionGaitRawSaysWhichBonesAreMissing) {
  const std::string path =
      testing::SharedMocapDir() + "/c3dio/sample_03/gait-raw.c3d";
  Result<Motion> m = ReadMotion(path);
  if (!m.ok()) GTEST_SKIP() << path << " is absent: " << m.status().message();
  const IndexedTake t = BuildTake(*m, TakeOptions());
  ASSERT_TRUE(t.performance.descriptor_note);
  const std::string& note = *t.performance.descriptor_note;
  EXPECT_NE(note.find("9 of the 17 bones missing"), std::string::npos) << note;
  EXPECT_NE(note.find("l_elbow-l_wrist"), std::string::npos) << note;
}

}  // namespace
}  // namespace kinesphere
