// Pose descriptors: a fixed-length vector that describes a body's pose at one
// frame (with the moments just before and after it) independently of where
// the performer stands, which way they face, how tall they are and how long
// their limbs are, the file's length unit and its up axis.
//
// Two steps:
//  1. MapSkeleton: the point names of a Motion (BVH joints or C3D/TRC marker
//     labels) are mapped once per take onto the canonical body below. Each
//     canonical joint becomes a list of point indices whose centroid is that
//     joint (one index for a skeleton joint, several for a virtual joint made
//     of markers).
//  2. FrameDescriptor: frame t of a take -> kDescriptorDim floats (the
//     directions of the canonical bones at t and 0.7 s before and after);
//     PoseDescriptor: one frame alone -> kPoseDim floats (the single-pose
//     form, for a pose that has no time around it).
//
// Thread safety: every function here is pure (no shared state); SkeletonMap is
// a plain value.
#ifndef KINESPHERE_DESCRIPTOR_H_
#define KINESPHERE_DESCRIPTOR_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "kinesphere/motion.h"
#include "kinesphere/status.h"

namespace kinesphere {

// The canonical body: 18 joints. The numeric values are the joints' order in
// SkeletonMap::points and (minus the pelvis) in the descriptor.
//  - kPelvis: the hips / root joint (the centre between the hip joints).
//  - kChest: the upper spine (Spine1/Spine2/Chest; the lowest available spine
//    joint when no upper one exists).
//  - kNeck: the base of the neck; for skeletons without a neck joint the
//    centroid of the two collar (clavicle) joints, else of the two shoulders.
//  - kHead: the head joint.
//  - k*Shoulder: the shoulder (gleno-humeral) joint, i.e. the top of the upper
//    arm - NOT the clavicle (CMU "LeftShoulder" is a clavicle, its "LeftArm"
//    is the shoulder).
//  - k*Elbow, k*Wrist: top of the forearm and of the hand.
//  - k*Hip: the hip joint (top of the thigh: CMU "LeftUpLeg", not
//    "LHipJoint").
//  - k*Knee, k*Ankle: top of the shin and of the foot.
//  - k*Toe: the ball of the foot (toe base); for skeletons without a toe joint
//    the foot's End Site.
enum class CanonicalJoint : int {
  kPelvis = 0,
  kChest,
  kNeck,
  kHead,
  kLeftShoulder,
  kLeftElbow,
  kLeftWrist,
  kRightShoulder,
  kRightElbow,
  kRightWrist,
  kLeftHip,
  kLeftKnee,
  kLeftAnkle,
  kLeftToe,
  kRightHip,
  kRightKnee,
  kRightAnkle,
  kRightToe,
};
inline constexpr int kCanonicalJointCount = 18;

// "pelvis", "chest", "neck", "head", "l_shoulder", ..., "r_toe".
std::string_view CanonicalJointName(CanonicalJoint joint);
// The joint of the other side (kLeftKnee <-> kRightKnee); centre joints map
// to themselves.
CanonicalJoint MirrorJoint(CanonicalJoint joint);

// The bones of the canonical body, as (parent, child) pairs: 17 bones
// pelvis-chest, chest-neck, neck-head, neck-shoulder, shoulder-elbow,
// elbow-wrist (x2), pelvis-hip, hip-knee, knee-ankle, ankle-toe (x2).
const std::vector<std::pair<CanonicalJoint, CanonicalJoint>>& CanonicalBones();

// How the points of one take form the canonical body.
struct SkeletonMap {
  enum class Source {
    kSkeleton,  // joint names (BVH, AMC)
    kMarkers,   // marker labels (C3D, TRC): the marker sets listed below
  };
  Source source = Source::kSkeleton;
  // points[j]: indices into Motion::point_names whose centroid is canonical
  // joint j; empty for a joint the take does not have (a partial map, see
  // MapSkeleton). Derived and
  // estimated marker joints are weighted combinations written as integer
  // multiplicities: an index repeated k times weighs k, an entry -1-i
  // subtracts point i (weight -1), and the joint is the weighted sum divided
  // by the net count (e.g. {a, a, b, b, -1-c} = (2a + 2b - c) / 3). A joint
  // with a negative entry is an estimate (an extrapolation) and needs every
  // one of its points present in a frame; other joints use the centroid of
  // their present points.
  std::array<std::vector<int>, kCanonicalJointCount> points;

  // "pelvis=Hips chest=Spine1 ... l_toe=lFoot/End" for logs and --verbose.
  // Weighted joints read "chest=(3*LSHO+3*RSHO+2*LASI+2*RASI+2*SACR)/12";
  // estimated ones (with a negative weight) end in "[estimated]", e.g.
  // "head=(6*LSHO+6*RSHO-LASI-RASI-SACR)/9[estimated]".
  std::string Describe(const std::vector<std::string>& point_names) const;
  // One joint's part of Describe, without "name=": "Hips",
  // "(3*LSHO+3*RSHO+2*LASI+2*RASI+2*SACR)/12", "...[estimated]".
  std::string DescribeJoint(CanonicalJoint joint,
                            const std::vector<std::string>& point_names) const;
};

// Maps the point names of a take onto the canonical body.
//
// Skeleton joint names are normalised first:
//  - any prefix up to the last ':' or '|' is dropped ("mixamorig:Hips",
//    "Subject:LASI"), as are the tokens "mixamorig", "joint", "jnt", "bip01"
//    ("joint_Root", "hips_JNT", "Bip01 L Thigh");
//  - the side is taken from a separate token l/r/left/right ("Shoulder_L",
//    "l_arm_JNT", "hand.R", "Bip01 L Thigh"), a CamelCase "Left"/"Right"
//    prefix or suffix ("LeftUpLeg", "ShoulderLeft"), or a single l/L/r/R
//    before an upper-case letter ("LHipJoint", "lShldr", "rButtock");
//  - what is left is lower-cased with non-alphanumerics removed ("UpLeg" ->
//    "upleg", "handIndex_01" -> "handindex01").
//  - names ending in "/End" or "_End" are End Sites (or chain ends like
//    Mixamo's "HeadTop_End"); they are only used as fallbacks (head, toe).
// Then, per canonical joint, the first synonym (in this order) that some
// point of the right side has wins:
//   pelvis:   hips hip pelvis root spinebase waist          (no side)
//   chest:    chest upperchest spine3 spine2 spine1 chest2 spinemid spine
//             abdomen ab torso lowerback                     (no side)
//   neck:     neck neck1 lowerneck; else centroid of the two collars
//             (collar clavicle clav, or "shoulder" when an arm joint exists),
//             else of the two canonical shoulders
//   head:     head; else headtop, head End Site
//   shoulder: upperarm arm shldr humerus shoulder
//   elbow:    forearm lowerarm elbow lowarm
//   wrist:    wrist hand
//   hip:      upleg upperleg thigh hip femur
//   knee:     leg lowerleg shin knee calf lowleg
//   ankle:    ankle foot
//   toe:      toebase toe toes ball; else "foot" when the ankle came from
//             "ankle"; else the End Site of the ankle joint
// This covers CMU (31 joints), Bandai Namco (22, joint_Root), Mixamo,
// Second Life / Daz (hip, abdomen, lShldr, lThigh ...), OptiTrack Arena,
// mocapbank, Boxing_Toes, PyMO, the *_JNT rig and Kinect-style names.
//
// When the names are not a skeleton, marker labels are tried. A label is
// compared upper-case, without any prefix up to the last ':' or '|'
// ("Subject:LASI", "Human1:PELV") and without the "#<n>" suffix the C3D reader
// gives duplicate labels ("RKNE#2" is one more RKNE marker: every marker with a
// matching label joins the group). A side suffix ("ASIS_L", "ASISl") also
// reads as the prefixed forms "LASIS" / "L_ASIS". Each joint is the centroid
// of the first complete group (every label present; "@" = L or R, "%" = Left
// or Right):
//   pelvis   {LASI,RASI,LPSI,RPSI} | {LASI,RASI,SACR} | {LASI,RASI,VSAC} |
//            {L_IAS,R_IAS,L_IPS,R_IPS} | {pLeftASI,pRightASI,pSacrum} |
//            {LASIS,RASIS,LPSIS,RPSIS} | {PELV} | {LHIP,RHIP} | {LASI,RASI} |
//            {L_IAS,R_IAS}
//   chest    {STRN,T10} | {CLAV,T10} | {STRN} | {T10} | {TV10,SXS} |
//            {pPX,pT8SpinalProcess} | {LTSP,UTSP}
//   neck     {C7,CLAV} | {C7} | {CLAV} | {CV7,SJN} | {pC7SpinalProcess,pIJ} |
//            {NECK}
//   head     {LFHD,RFHD,LBHD,RBHD} | {LFHD,RFHD} | {LBHD,RBHD} |
//            {pLeftAuricularis,pRightAuricularis,pBackOfHead,pTopOfHead} |
//            {HEAD}
//   shoulder {@UAR} | {@SHO} | {@_SAA} | {p%Acromion}
//   elbow    {@ELB} | {@_HLE,@_HME} | {p%ArmLatEpicondyle,p%ArmMedEpicondyle}
//            | {@LAR}
//   wrist    {@WRA,@WRB} | {@WRA} | {@WRB} | {@WRI} | {@_RSP,@_USP} |
//            {@_RSP,@_UHE} | {@_RSP} | {p%RadialStyloid,p%UlnarStyloid} |
//            {@HAN}
//   hip      {@ASI,@PSI} | {@ASI,SACR} | {@ASI,VSAC} | {@_FTC} |
//            {p%GreaterTrochanter} | {@ULE} | {@HIP} | {@ASI}
//   knee     {@KNE,@KNM} | {@KNE} | {@_FLE,@_FME} |
//            {p%KneeLatEpicondyle,p%KneeMedEpicondyle} | {@LLE}
//   ankle    {@ANK,@MED} | {@ANK} | {@_FAL,@_TAM} |
//            {p%LatMalleolus,p%MedMalleolus} | {@FOO}
//   toe      {@TOE} | {@_FM2} | {@_FM1,@_FM5} |
//            {p%FirstMetatarsal,p%FifthMetatarsal} | {p%Toe} |
//            ART estimate 11*@FOO - 7*@FOOY - 3*@FOOZ (below)
// The sets: Vicon Plug-in Gait (full body and its lower-body + arms subsets),
// Motion Analysis / EVaRT (VSAC sacrum, LHIP/RHIP trochanters), ISB/AMMR
// (Rehazenter: L_IAS, CV7, SJN, L_SAA, L_HLE ...), Xsens MVN virtual markers
// (pLeftASI, pC7SpinalProcess, ...) and ART body segments (PELV, LTSP/UTSP,
// NECK, HEAD, LUAR upper arm, LLAR lower arm, LHAN hand, LULE upper leg, LLLE
// lower leg, LFOO foot; ART's LSHO is the clavicle segment and is not used;
// the *Y / *Z axis points of each 6DOF segment are only used for the toe).
// Joints a set lacks are then derived or estimated (and Describe says so):
//   neck  = midpoint of the two shoulders (no C7/CLAV/neck markers);
//   chest = midpoint of neck and pelvis (no STRN/T10/spine markers);
//   head  = neck + (neck - pelvis) / 3 [estimated] (no head markers): a third
//           of the pelvis-to-neck trunk vector above the neck (measured on the
//           Xsens and ART takes with head markers: 0.31-0.37);
//   toe (ART, which has no toe segment) = the foot origin + 140 mm forwards
//           and 60 mm down in the foot segment's axes, from its axis points
//           20 mm along local +y (backwards) and +z (up): FOO + 7 (FOO - FOOY)
//           - 3 (FOOZ - FOO) [estimated].
// Sets with no full body (a foot/shank/thigh/pelvis cluster set, one arm,
// hands only, numbered channels, facial markers) do not map.
//
// A reading that misses a few joints still maps (a partial map: the
// missing joints' lists are empty, and Describe calls them "-") when the
// bones touching them are at most kMaxMissingBones and both hips or both
// shoulders are there: a marker set without a wrist marker, a skeleton
// without toes. Its descriptors are partial (below). A whole reading is
// preferred to a partial one; of two partial ones, the one missing fewer.
//
// Errors: InvalidArgument naming the canonical joints that could not be found
// by the reading that found the most (both when they tie; the marker reading
// only when some markers matched), e.g. "cannot map the points onto the
// canonical body: no joint for pelvis, chest, ..., r_toe (as a skeleton)" or
// "...: no markers for neck, head, l_shoulder, ... (as markers: Plug-in Gait,
// Motion Analysis, ISB, Xsens MVN, ART)".
Result<SkeletonMap> MapSkeleton(const std::vector<std::string>& point_names);

// For a pose given by some joints only (--pose-json with the arms, say):
// MapSkeleton when that maps; else the reading (skeleton or markers) that
// forms the most bones, with any number missing, as long as one bone and a
// heading (both hips or both shoulders) are there. `unused` (optional)
// gets, when the map is partial, the names that form no canonical joint.
// Errors as MapSkeleton's, or naming the pair a heading needs.
Result<SkeletonMap> MapPartialSkeleton(const std::vector<std::string>& names,
                                       std::vector<std::string>* unused);
// Joint names the skeleton reading knows, one per canonical joint, as a
// BVH names them ("Hips", "Spine1", "Neck", "Head", "LeftArm", ...): for
// "did you mean" and the lists of accepted names.
const std::vector<std::string>& AcceptedJointNames();

// ---------------------------------------------------------------------------
// Marker maps: for marker sets the built-in rules do not know (unlabelled
// "ChannelNNN", a lab's own labels). A small CSV, one line per marker:
//
//   label,joint[,weight]
//
// `joint` a canonical joint name (CanonicalJointName: pelvis, chest, neck,
// head, l_shoulder, l_elbow, l_wrist, r_shoulder, r_elbow, r_wrist, l_hip,
// l_knee, l_ankle, l_toe, r_hip, r_knee, r_ankle, r_toe); the joint is the
// weighted mean sum(w x) / sum(w) of its labels (weight 1 when omitted;
// negative weights allowed for extrapolated points, as MoCap Toolbox's
// m2jpar); labels compared as the built-in rules compare them (upper case,
// without a "Subject:" prefix). A first line "label,joint[,weight]" is a
// header; blank lines and lines starting with '#' are skipped. Weights are
// kept as integer multiplicities (SkeletonMap::points) of their sum: any
// with at most 3 decimals (a denominator up to 2520 after normalising).
struct MarkerMapEntry {
  std::string label;
  CanonicalJoint joint = CanonicalJoint::kPelvis;
  double weight = 1;
  int line = 0;  // 1-based
};
struct MarkerMap {
  std::string path;  // as given
  std::vector<MarkerMapEntry> entries;
  // Lines skipped with a reason ("MAP:7: 'elbow' is not a canonical joint
  // name; did you mean 'l_elbow'?"): warnings, not errors.
  std::vector<std::string> warnings;
};
// Parses a map; errors (InvalidArgument, "path:line: ...") for a line
// without two fields or a weight that is not a number; unknown joint names
// are warnings.
Result<MarkerMap> ParseMarkerMap(const std::string& text,
                                 const std::string& path);
// The canonical body of `point_names` by `map` (Source::kMarkers). Joints
// the map does not give are derived as MapSkeleton derives them (neck from
// the shoulders, chest, an estimated head) when it can; labels of the map
// absent from the names are warnings naming the map's line (appended to
// `warnings`). The result may be partial as MapSkeleton's; an error when
// the map gives no usable body.
Result<SkeletonMap> ApplyMarkerMap(const MarkerMap& map,
                                   const std::vector<std::string>& point_names,
                                   std::vector<std::string>* warnings);

// ---------------------------------------------------------------------------
// The pose descriptor, version 3 (kDescriptorVersion).
//
// Chosen by measurement (bench/retrieval_bench.cc on the Bandai takes of
// ../shared/mocap, see bench/README.md): a style that leans or twists the
// trunk moves every joint position relative to the pelvis (version 1), but
// only the trunk's own bones when the pose is told by bone directions; and a
// pose is told apart from a similar one of another movement by where the
// body comes from and goes to, so the pose is taken with its context in
// time.
//
// Definition, for frame t of a take (frames 0-based):
//  1. J_j(f) = the canonical joints of frame f (the centroid, or documented
//     estimate, of their points, see SkeletonMap), in metres, y-up (ToYUp in
//     motion.h).
//  2. The heading of frame t: h = (J_r_hip - J_l_hip) + (J_r_shoulder -
//     J_l_shoulder) of frame t, projected onto the floor (x-z); the hips'
//     vector alone when that is shorter than 1e-9 m; no rotation when that is
//     degenerate too. R_t = the rotation about +y that turns h onto +x (the
//     performer's right is +x, up +y, the performer faces -z).
//  3. For each of the 17 CanonicalBones b = (parent, child), in that order:
//     u_b(f) = R_t (J_child(f) - J_parent(f)) / |J_child(f) - J_parent(f)|,
//     the bone's direction (a unit vector; the zero vector for a bone
//     shorter than 1e-9 m, e.g. a derived joint that coincides with its
//     parent). Lengths are dropped: no body-size scale is needed, and limb
//     proportions (a tall or a small performer) change nothing.
//  4. Weights: w_b = kTrunkBoneWeight (0.5) for the trunk bones pelvis-chest,
//     chest-neck and neck-head, where a style's lean lives; 1 for the others.
//  5. The single-pose form of frame f seen from frame t's heading:
//     P(f; t) = (w_b u_b(f))_b, x y z per bone: kPoseDim = 51 floats.
//  6. The context form (what the catalog stores for every key-frame):
//     D(t) = [P(t - d; t), P(t; t), P(t + d; t)] / sqrt(kContextSamples),
//     d = max(1, round(kContextOffsetS * fps)) frames: kDescriptorDim = 153
//     floats. Past the take's ends the context frame is clamped to the first
//     or last frame (so a key-frame near the start compares its beginning
//     with the take's first frame). A context frame that lacks a bone frame
//     t has (markers missing in a gap) is replaced by the nearest frame
//     between it and t that has them all, so a gap never puts garbage into
//     the vector.
//  7. Missing bones (version 3). Before the descriptors are made, each
//     point's gaps of at most MaxBridgedGap(fps) frames (kMaxBridgedGapS,
//     at least kMinBridgedGapFrames) with the point present on both sides
//     are bridged by linear interpolation (BridgeGaps; the volume curve is
//     never bridged: it is of the points present). A bone whose joints
//     cannot both be formed at frame t after that, or shorter than 1e-9 m,
//     is missing: its three values are 0 in every sample (a present bone's
//     are never all 0, being a unit vector times its weight), so the
//     descriptor carries its own bone mask (BoneMaskOf). Frame t gets a
//     partial descriptor with at most kMaxMissingBones bones missing and a
//     heading (both hips or both shoulders: the pair present alone gives
//     the heading then); with more missing, or no heading, it has none.
//  The single-pose form of t is the middle third of D(t) times
//  sqrt(kContextSamples) (SinglePoseOf): a pose that has no time around it
//  (--pose-json, a take of one frame) is compared with the middle parts of
//  the stored descriptors.
//
// The distance (DescriptorDistance) is plain L2 when both descriptors have
// every bone. Otherwise it is taken over the bones both have, normalised to
// the whole body's weight: d^2 = sum_{b in A and B} |x_b - y_b|^2 *
// W / W_AB, with W = sum_b w_b^2 (14.75) and W_AB the same sum over the
// shared bones, so that partial and whole descriptors share one scale (the
// mean per unit of weight, as if the missing bones had moved as the rest).
// No shared bone: +infinity. Its scale: for the single
// form, sqrt(sum_b w_b^2 |u_b - u'_b|^2), where |u - u'| = 2 sin(angle / 2)
// for two bone directions an angle apart: one limb bone turned by 60 degrees
// is 1.0, by 90 degrees 1.41; the largest possible distance is
// 2 sqrt(14 + 3 * 0.25) = 7.7. The context form divides by sqrt(3), so its
// distance is the root mean square of the three single-pose distances: the
// same pose held still scores the same in both forms. What one content
// scores across styles, and where "nothing close" begins, is measured in
// bench/README.md (kNothingCloseDistance in pose_search.h).
inline constexpr int kDescriptorVersion = 3;
inline constexpr int kBoneCount = 17;
inline constexpr int kPoseDim = kBoneCount * 3;  // 51: the single-pose form
inline constexpr int kContextSamples = 3;
inline constexpr double kContextOffsetS = 0.7;
inline constexpr int kDescriptorDim = kContextSamples * kPoseDim;  // 153
inline constexpr double kTrunkBoneWeight = 0.5;
// A key-frame may miss this many of the 17 bones and keep a (partial)
// descriptor: one canonical joint lost costs one to four bones (a wrist
// one, a knee two, the pelvis three, the neck four).
inline constexpr int kMaxMissingBones = 4;
// Bit b: CanonicalBones()[b] is present.
inline constexpr std::uint32_t kAllBones = (1u << kBoneCount) - 1;
// Gaps bridged for the descriptors: at most this long (seconds; 12 frames
// at 120 Hz), and never shorter than kMinBridgedGapFrames frames. As MoCap
// Toolbox's mcfillgaps(d, maxfill) and Vicon Nexus' gap filling, short
// dropouts are bridged and longer ones left missing: a linear bridge of
// 0.1 s errs by at most a x (0.1 s)^2 / 8 for an acceleration a, 1.3 cm at
// 10 m/s^2, a fast dancer's wrist.
inline constexpr double kMaxBridgedGapS = 0.1;
inline constexpr int kMinBridgedGapFrames = 3;
// max(kMinBridgedGapFrames, round(kMaxBridgedGapS * fps)).
int MaxBridgedGap(double fps);
// `motion` with every gap of each point of at most `max_frames` frames that
// has the point present on both sides filled by linear interpolation (and
// marked present); *bridged (optional) gets the number of gaps filled.
// Longer gaps and gaps at the take's ends stay missing. Pure.
Motion BridgeGaps(const Motion& motion, int max_frames, int* bridged = nullptr);
// The bones present in a version-2/3 descriptor of either form (kPoseDim or
// kDescriptorDim values; the middle sample of the context form): bit b set
// when bone b's values are not all 0. kAllBones for other sizes.
std::uint32_t BoneMaskOf(const float* d, std::size_t dim);
// How many bones `mask` has (its bits set).
int BonesIn(std::uint32_t mask);
// The bones of `mask` missing, as "l_elbow-l_wrist, r_knee-r_ankle".
std::string MissingBonesText(std::uint32_t mask);
// "l_elbow-l_wrist".
std::string BoneName(int bone);

// The forms of descriptor a pose search compares (pose_search.h: the answer
// names the one searched).
enum class PoseForm {
  kContext,  // version 2, the pose with its context in time (153 floats)
  kSingle,   // version 2, the single-pose form (51)
  kV1,       // version 1 (an old catalog), joint positions (51)
};
// "context", "single", "v1".
constexpr std::string_view PoseFormName(PoseForm form) {
  switch (form) {
    case PoseForm::kContext:
      return "context";
    case PoseForm::kSingle:
      return "single";
    case PoseForm::kV1:
      break;
  }
  return "v1";
}

// The context form D(f) of frame `f` of `motion` (kDescriptorDim floats,
// definition above; `motion` as read: its gaps are not bridged here, see
// BridgeGaps). Errors (InvalidArgument) name the frame: out of range, more
// than kMaxMissingBones bones missing at frame f (named), or no heading.
Result<std::vector<float>> FrameDescriptor(const Motion& motion,
                                           const SkeletonMap& map, int f);

// The single-pose form P(f; f) of one frame (kPoseDim floats): `frame`
// holds point_count*3 values in `unit` and the axes of `up`; `present` is
// point_count flags or nullptr (all present); a joint `map` leaves empty is
// missing. Fails (InvalidArgument) when more than `max_missing` bones are
// missing (named) or there is no heading.
Result<std::vector<float>> PoseDescriptor(const double* frame,
                                          std::size_t point_count,
                                          const std::uint8_t* present,
                                          const SkeletonMap& map, Unit unit,
                                          UpAxis up,
                                          int max_missing = kMaxMissingBones);

// The single-pose form P(f; f) of frame `f` of `motion` (kPoseDim floats)
// and its heading angle theta = atan2(h_z, h_x) in radians (step 2 above;
// 0 when the heading is degenerate): R_t turns a vector v into (v_x cos
// theta + v_z sin theta, v_y, -v_x sin theta + v_z cos theta). What the 10
// fps rows of a take are stored as (pose_track.h). Missing bones are 0 as
// in FrameDescriptor (a partial pose). Errors as for FrameDescriptor.
struct FramePose {
  std::vector<float> pose;
  double heading = 0;
};
Result<FramePose> FramePoseOf(const Motion& motion, const SkeletonMap& map,
                              int f);

// The single-pose form of a stored context descriptor (its middle third,
// rescaled); `d` must have kDescriptorDim values (else it is returned
// unchanged).
std::vector<float> SinglePoseOf(const std::vector<float>& d);

// The descriptor of the mirror-image pose (left and right swapped, x
// negated), for either version-2 form (kPoseDim or kDescriptorDim values;
// other sizes are returned unchanged). Equals the descriptor of the mirrored
// motion. MirrorDescriptor(MirrorDescriptor(d)) == d.
std::vector<float> MirrorDescriptor(const std::vector<float>& d);

// The distance above (plain L2 for two whole descriptors, else over the
// shared bones, normalised); sizes must match (else +infinity). Not squared.
float DescriptorDistance(const std::vector<float>& a,
                         const std::vector<float>& b);
// The same for rows of `dim` floats, summed in double in bone order: when
// both rows have every bone, exactly the plain L2 distance summed in
// order. For dims other than kPoseDim and kDescriptorDim, plain L2.
double MaskedDistance(const float* a, const float* b, std::size_t dim);

// ---------------------------------------------------------------------------
// Version 1 (catalogs indexed by builds before version 2 hold these; a query
// on such a catalog computes its pose the same way until it is re-indexed).
//
//  1. J_j as above, in metres, y-up; translated so that J_pelvis = 0.
//  2. Rotated about +y by the heading of the frame (as above).
//  3. Divided by the body size (TakeBodySize, or the frame's own
//     FrameBodySize when `body_size_m` <= 0).
//  4. J_chest, J_neck, ..., J_r_toe (pelvis omitted) as x y z: 51 floats.
// Distance: L2 in body-size units (0.01 ~ 4.5 cm summed in quadrature over
// the 17 joints for an adult).
inline constexpr int kDescriptorV1Dim = (kCanonicalJointCount - 1) * 3;

// The body size of one frame in metres: the sum of the lengths of the 17
// CanonicalBones (about 4.3-4.6 m for an adult). `frame`/`present` as in
// PoseDescriptor. Fails when a canonical joint has no present point or the
// size is not positive.
Result<double> FrameBodySize(const double* frame, std::size_t point_count,
                             const std::uint8_t* present,
                             const SkeletonMap& map, Unit unit);

// A take-wide body size in metres: the median of FrameBodySize over up to
// `max_samples` evenly spaced frames where it can be measured. Fails when no
// frame can be measured.
Result<double> TakeBodySize(const Motion& motion, const SkeletonMap& map,
                            int max_samples = 512);

// The version-1 descriptor of one frame (kDescriptorV1Dim floats).
Result<std::vector<float>> ComputeDescriptorV1(
    const double* frame, std::size_t point_count, const std::uint8_t* present,
    const SkeletonMap& map, Unit unit, UpAxis up, double body_size_m);
// The same for frame `f` of `motion`; errors name the frame.
Result<std::vector<float>> FrameDescriptorV1(const Motion& motion,
                                             const SkeletonMap& map, int f,
                                             double body_size_m);
// Version 1's mirror image (left and right joints swapped, x negated);
// other sizes than kDescriptorV1Dim are returned unchanged.
std::vector<float> MirrorDescriptorV1(const std::vector<float>& d);

// ---------------------------------------------------------------------------
// For pictures.

// The canonical joints of one frame, as the descriptor forms them, in the
// frame's own axes and `unit`'s metres. `frame`/`present` as in
// PoseDescriptor. Fails when a canonical joint has no present point.
Result<std::array<std::array<double, 3>, kCanonicalJointCount>>
CanonicalJointPositions(const double* frame, std::size_t point_count,
                        const std::uint8_t* present, const SkeletonMap& map,
                        Unit unit);

// The rotation about the up axis that turns the performer to face the
// viewer of a front view (x to the viewer's right, y up, z toward the
// viewer): returns {cos t, sin t} with which x' = x cos t + z sin t,
// z' = -x sin t + z cos t, applied to y-up coordinates, puts the performer's
// left-to-right direction (hips' plus shoulders', as in the descriptor)
// along -x. `frame`/`present` as in PoseDescriptor; the frame's axes are
// y-up (convert z-up data first). Fails when a hip or shoulder is missing.
Result<std::array<double, 2>> FrontViewRotation(const double* frame,
                                                std::size_t point_count,
                                                const std::uint8_t* present,
                                                const SkeletonMap& map);

}  // namespace kinesphere

#endif  // KINESPHERE_DESCRIPTOR_H_
