// Pose descriptors: a fixed-length vector that describes a body's pose in one
// frame independently of where the performer stands, which way they face, how
// tall they are, the file's length unit and its up axis.
//
// Two steps:
//  1. MapSkeleton: the point names of a Motion (BVH joints or C3D/TRC marker
//     labels) are mapped once per take onto the canonical body below. Each
//     canonical joint becomes a list of point indices whose centroid is that
//     joint (one index for a skeleton joint, several for a virtual joint made
//     of markers).
//  2. ComputeDescriptor: one frame's positions -> kDescriptorDim floats.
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
  // joint j. Never empty in a map returned by MapSkeleton. Derived and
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
// Errors: InvalidArgument naming the canonical joints that could not be found
// by the reading that found the most (both when they tie; the marker reading
// only when some markers matched), e.g. "cannot map the points onto the
// canonical body: no joint for pelvis, chest, ..., r_toe (as a skeleton)" or
// "...: no markers for neck, head, l_shoulder, ... (as markers: Plug-in Gait,
// Motion Analysis, ISB, Xsens MVN, ART)".
Result<SkeletonMap> MapSkeleton(const std::vector<std::string>& point_names);

// Descriptor layout: canonical joints 1..17 (all but the pelvis) in
// CanonicalJoint order, x y z each.
inline constexpr int kDescriptorJoints = kCanonicalJointCount - 1;
inline constexpr int kDescriptorDim = kDescriptorJoints * 3;  // 51

// The body size of one frame in metres: the sum of the lengths of the 17
// CanonicalBones (about 4.3-4.6 m for an adult). Invariant to translation and
// rotation, proportional to scale. `frame` holds point_count*3 values in
// `unit`; `present` is point_count flags or nullptr (all present). Fails when
// a canonical joint has no present point or the size is not positive.
Result<double> FrameBodySize(const double* frame, std::size_t point_count,
                             const std::uint8_t* present,
                             const SkeletonMap& map, Unit unit);

// A take-wide body size in metres: the median of FrameBodySize over up to
// `max_samples` evenly spaced frames where it can be measured (robust to gaps,
// marker wobble and single bad frames). Recommended for ComputeDescriptor so
// that bone-length noise does not change the scale frame to frame. Fails when
// no frame can be measured.
Result<double> TakeBodySize(const Motion& motion, const SkeletonMap& map,
                            int max_samples = 512);

// The pose descriptor of one frame. Definition:
//  1. J_j = centroid of the present points of canonical joint j (the weighted
//     combination for derived and estimated joints, see SkeletonMap), in metres
//     (positions * MetresPer(unit)).
//  2. Convert to y-up (ToYUp in motion.h): for UpAxis::kZ, (x, y, z) ->
//     (x, z, -y); for UpAxis::kX, (x, y, z) -> (-y, x, z) (proper
//     rotations; y-up data is unchanged).
//  3. Translate: J_j -= J_pelvis.
//  4. Heading: h = (J_r_hip - J_l_hip) + (J_r_shoulder - J_l_shoulder),
//     projected onto the floor (x-z plane); if shorter than 1e-9 m, the
//     hips' vector alone; if that is degenerate too, no rotation. Rotate
//     every joint about +y so that h points along +x (the performer's right
//     is +x, up is +y; in a right-handed frame the performer then faces -z).
//  5. Scale: divide by `body_size_m` (metres); when `body_size_m` <= 0 the
//     frame's own FrameBodySize is used. Values are dimensionless, typically
//     |v| < 0.25.
//  6. Output J_chest, J_neck, ..., J_r_toe (CanonicalJoint order, pelvis
//     omitted) as x y z floats: kDescriptorDim values.
// So the plain L2 distance between two descriptors is a body-size-relative
// joint-position distance (0.01 ~ 4.5 cm summed in quadrature over 17 joints
// for an adult).
// `frame`/`present` as in FrameBodySize. Fails (InvalidArgument) when a
// canonical joint has no present point in this frame or the size is not
// positive.
Result<std::vector<float>> ComputeDescriptor(const double* frame,
                                             std::size_t point_count,
                                             const std::uint8_t* present,
                                             const SkeletonMap& map, Unit unit,
                                             UpAxis up, double body_size_m);

// Convenience: the descriptor of frame `f` of `motion` (its unit, up axis and
// present mask). Error messages name the frame.
Result<std::vector<float>> FrameDescriptor(const Motion& motion,
                                           const SkeletonMap& map, int f,
                                           double body_size_m);

// The canonical joints of one frame, as the descriptor forms them (each the
// centroid, or documented estimate, of its points), in the frame's own axes
// and `unit`'s metres. `frame`/`present` as in FrameBodySize. Fails when a
// canonical joint has no present point.
Result<std::array<std::array<double, 3>, kCanonicalJointCount>>
CanonicalJointPositions(const double* frame, std::size_t point_count,
                        const std::uint8_t* present, const SkeletonMap& map,
                        Unit unit);

// The rotation about the up axis that turns the performer to face the
// viewer of a front view (x to the viewer's right, y up, z toward the
// viewer): returns {cos t, sin t} with which x' = x cos t + z sin t,
// z' = -x sin t + z cos t, applied to y-up coordinates, puts the performer's
// left-to-right direction (hips' plus shoulders', as in the descriptor)
// along -x. `frame`/`present` as in FrameBodySize; the frame's axes are
// y-up (convert z-up data first). Fails when a hip or shoulder is missing.
Result<std::array<double, 2>> FrontViewRotation(const double* frame,
                                                std::size_t point_count,
                                                const std::uint8_t* present,
                                                const SkeletonMap& map);

// The descriptor of the mirror-image pose: left and right joints swapped and
// x negated. Equals the descriptor of the mirrored motion (world x reflected,
// left/right labels swapped). MirrorDescriptor(MirrorDescriptor(d)) == d.
// `d` must have kDescriptorDim values (otherwise it is returned unchanged).
std::vector<float> MirrorDescriptor(const std::vector<float>& d);

// Plain (not squared) L2 distance; sizes must match (else +infinity).
float DescriptorDistance(const std::vector<float>& a,
                         const std::vector<float>& b);

}  // namespace kinesphere

#endif  // KINESPHERE_DESCRIPTOR_H_
