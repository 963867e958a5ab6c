// MapSkeleton: point names -> canonical body (see descriptor.h for the rules).
#include <algorithm>
#include <cctype>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "kinesphere/descriptor.h"

namespace kinesphere {
namespace {

using J = CanonicalJoint;

constexpr std::string_view kJointNames[kCanonicalJointCount] = {
    "pelvis",  "chest",      "neck",    "head",    "l_shoulder", "l_elbow",
    "l_wrist", "r_shoulder", "r_elbow", "r_wrist", "l_hip",      "l_knee",
    "l_ankle", "l_toe",      "r_hip",   "r_knee",  "r_ankle",    "r_toe"};

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

bool EndsWithNoCase(std::string_view s, std::string_view suffix) {
  if (s.size() < suffix.size()) return false;
  return Lower(s.substr(s.size() - suffix.size())) == Lower(suffix);
}

bool StartsWithNoCase(std::string_view s, std::string_view prefix) {
  if (s.size() < prefix.size()) return false;
  return Lower(s.substr(0, prefix.size())) == Lower(prefix);
}

// Side: 0 none, 'L', 'R'.
struct ParsedName {
  char side = 0;
  std::string base;  // lower-case alphanumerics
  bool end_site = false;
};

ParsedName ParseJointName(std::string_view name) {
  ParsedName out;
  std::string s(name);
  // End Sites: "<joint>/End", "<joint>_End", "<joint> End".
  for (std::string_view suffix : {"/End", "_End", " End", ".End"}) {
    if (s.size() > suffix.size() && EndsWithNoCase(s, suffix)) {
      out.end_site = true;
      s.resize(s.size() - suffix.size());
      break;
    }
  }
  // Namespace prefixes: "mixamorig:Hips", "Subject|Hips".
  std::size_t cut = s.find_last_of(":|");
  if (cut != std::string::npos) s = s.substr(cut + 1);

  // Tokens split on separators.
  std::vector<std::string> tokens;
  std::string cur;
  for (char c : s) {
    if (c == '_' || c == '.' || c == '-' || c == ' ' || c == '\t') {
      if (!cur.empty()) tokens.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) tokens.push_back(cur);

  std::vector<std::string> kept;
  for (std::string& t : tokens) {
    std::string lt = Lower(t);
    if (lt == "mixamorig" || lt == "joint" || lt == "jnt" || lt == "bip01" ||
        lt == "bip001") {
      continue;
    }
    if (out.side == 0 && (lt == "l" || lt == "left")) {
      out.side = 'L';
      continue;
    }
    if (out.side == 0 && (lt == "r" || lt == "right")) {
      out.side = 'R';
      continue;
    }
    // "mixamorigHips" (no separator).
    if (StartsWithNoCase(t, "mixamorig") && t.size() > 9) t = t.substr(9);
    kept.push_back(t);
  }
  std::string joined;
  for (const std::string& t : kept) joined += t;

  if (out.side == 0 && !joined.empty()) {
    if (StartsWithNoCase(joined, "left") && joined.size() > 4) {
      out.side = 'L';
      joined = joined.substr(4);
    } else if (StartsWithNoCase(joined, "right") && joined.size() > 5) {
      out.side = 'R';
      joined = joined.substr(5);
    } else if (joined.size() > 4 && EndsWithNoCase(joined, "left") &&
               std::isupper(
                   static_cast<unsigned char>(joined[joined.size() - 4]))) {
      out.side = 'L';  // "ShoulderLeft" (Kinect)
      joined.resize(joined.size() - 4);
    } else if (joined.size() > 5 && EndsWithNoCase(joined, "right") &&
               std::isupper(
                   static_cast<unsigned char>(joined[joined.size() - 5]))) {
      out.side = 'R';
      joined.resize(joined.size() - 5);
    } else if (joined.size() > 1 &&
               std::isupper(static_cast<unsigned char>(joined[1])) &&
               (joined[0] == 'L' || joined[0] == 'l' || joined[0] == 'R' ||
                joined[0] == 'r')) {
      // "LHipJoint", "lShldr", "RThumb". Not "LASI"-style all-caps words of
      // three or more capitals, which are marker labels, unless followed by a
      // lower-case letter ("LHipJoint" has 'i' at [2]).
      bool all_caps = true;
      for (char c : joined) {
        if (std::islower(static_cast<unsigned char>(c))) all_caps = false;
      }
      if (!all_caps) {
        out.side = (joined[0] == 'L' || joined[0] == 'l') ? 'L' : 'R';
        joined = joined.substr(1);
      }
    }
  }
  for (char c : joined) {
    if (std::isalnum(static_cast<unsigned char>(c))) {
      out.base +=
          static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    }
  }
  return out;
}

class NameTable {
 public:
  explicit NameTable(const std::vector<std::string>& names) {
    parsed_.reserve(names.size());
    for (const std::string& n : names) parsed_.push_back(ParseJointName(n));
  }
  // First joint (not End Site) with this side and base.
  std::optional<int> Find(char side, std::string_view base) const {
    for (std::size_t i = 0; i < parsed_.size(); ++i) {
      if (!parsed_[i].end_site && parsed_[i].side == side &&
          parsed_[i].base == base) {
        return static_cast<int>(i);
      }
    }
    return std::nullopt;
  }
  std::optional<int> FindEnd(char side, std::string_view base) const {
    for (std::size_t i = 0; i < parsed_.size(); ++i) {
      if (parsed_[i].end_site && parsed_[i].side == side &&
          parsed_[i].base == base) {
        return static_cast<int>(i);
      }
    }
    return std::nullopt;
  }
  // First synonym found; `which` receives the synonym's position.
  std::optional<int> FindAny(char side,
                             const std::vector<std::string_view>& synonyms,
                             std::size_t* which = nullptr) const {
    for (std::size_t k = 0; k < synonyms.size(); ++k) {
      if (auto i = Find(side, synonyms[k])) {
        if (which) *which = k;
        return i;
      }
    }
    return std::nullopt;
  }
  const ParsedName& parsed(int i) const { return parsed_[i]; }

 private:
  std::vector<ParsedName> parsed_;
};

const std::vector<std::string_view> kPelvis = {"hips", "hip",       "pelvis",
                                               "root", "spinebase", "waist"};
const std::vector<std::string_view> kChest = {
    "chest",    "upperchest", "spine3",  "spine2", "spine1", "chest2",
    "spinemid", "spine",      "abdomen", "ab",     "torso",  "lowerback"};
const std::vector<std::string_view> kNeck = {"neck", "neck1", "lowerneck"};
const std::vector<std::string_view> kShoulder = {"upperarm", "arm", "shldr",
                                                 "humerus", "shoulder"};
const std::vector<std::string_view> kCollar = {"collar", "clavicle", "clav"};
const std::vector<std::string_view> kElbow = {"forearm", "lowerarm", "elbow",
                                              "lowarm"};
const std::vector<std::string_view> kWrist = {"wrist", "hand"};
const std::vector<std::string_view> kHip = {"upleg", "upperleg", "thigh", "hip",
                                            "femur"};
const std::vector<std::string_view> kKnee = {"leg",  "lowerleg", "shin",
                                             "knee", "calf",     "lowleg"};
const std::vector<std::string_view> kAnkle = {"ankle", "foot"};
const std::vector<std::string_view> kToe = {"toebase", "toe", "toes", "ball"};

J Sided(char side, J left, J right) { return side == 'L' ? left : right; }

// Returns the missing joints' names (empty on success).
std::vector<std::string> MapAsSkeleton(const std::vector<std::string>& names,
                                       SkeletonMap* map) {
  NameTable t(names);
  auto set = [&](J j, int i) { map->points[static_cast<int>(j)] = {i}; };
  if (auto i = t.FindAny(0, kPelvis)) set(J::kPelvis, *i);
  if (auto i = t.FindAny(0, kChest)) set(J::kChest, *i);
  if (auto i = t.FindAny(0, {"head"})) {
    set(J::kHead, *i);
  } else if (auto i = t.FindAny(0, {"headtop"})) {
    set(J::kHead, *i);
  } else if (auto e = t.FindEnd(0, "headtop")) {
    set(J::kHead, *e);
  } else if (auto e = t.FindEnd(0, "head")) {
    set(J::kHead, *e);
  }
  std::optional<int> collar[2];
  for (char side : {'L', 'R'}) {
    const int s = side == 'L' ? 0 : 1;
    std::size_t which = 0;
    if (auto i = t.FindAny(side, kShoulder, &which)) {
      set(Sided(side, J::kLeftShoulder, J::kRightShoulder), *i);
      // A "shoulder" joint next to an arm joint is the clavicle.
      if (kShoulder[which] != "shoulder") collar[s] = t.Find(side, "shoulder");
    }
    if (!collar[s]) collar[s] = t.FindAny(side, kCollar);
    if (auto i = t.FindAny(side, kElbow))
      set(Sided(side, J::kLeftElbow, J::kRightElbow), *i);
    if (auto i = t.FindAny(side, kWrist))
      set(Sided(side, J::kLeftWrist, J::kRightWrist), *i);
    if (auto i = t.FindAny(side, kHip))
      set(Sided(side, J::kLeftHip, J::kRightHip), *i);
    if (auto i = t.FindAny(side, kKnee))
      set(Sided(side, J::kLeftKnee, J::kRightKnee), *i);
    std::size_t ankle_which = 0;
    std::optional<int> ankle = t.FindAny(side, kAnkle, &ankle_which);
    if (ankle) set(Sided(side, J::kLeftAnkle, J::kRightAnkle), *ankle);
    std::optional<int> toe = t.FindAny(side, kToe);
    if (!toe && ankle && kAnkle[ankle_which] == "ankle")
      toe = t.Find(side, "foot");
    if (!toe && ankle) toe = t.FindEnd(side, t.parsed(*ankle).base);
    if (toe) set(Sided(side, J::kLeftToe, J::kRightToe), *toe);
  }
  if (auto i = t.FindAny(0, kNeck)) {
    set(J::kNeck, *i);
  } else if (collar[0] && collar[1]) {
    map->points[static_cast<int>(J::kNeck)] = {*collar[0], *collar[1]};
  } else {
    const auto& ls = map->points[static_cast<int>(J::kLeftShoulder)];
    const auto& rs = map->points[static_cast<int>(J::kRightShoulder)];
    if (!ls.empty() && !rs.empty())
      map->points[static_cast<int>(J::kNeck)] = {ls[0], rs[0]};
  }
  std::vector<std::string> missing;
  for (int j = 0; j < kCanonicalJointCount; ++j) {
    if (map->points[j].empty()) missing.emplace_back(kJointNames[j]);
  }
  return missing;
}

// Marker groups: for each canonical joint, alternatives tried in order; "@"
// stands for the side letter ('L'/'R') in sided groups.
struct MarkerRule {
  J left;
  J right;  // == left for centre joints
  std::vector<std::vector<std::string_view>> groups;
};

const std::vector<MarkerRule>& MarkerRules() {
  static const std::vector<MarkerRule> rules = {
      {J::kPelvis,
       J::kPelvis,
       {{"LASI", "RASI", "LPSI", "RPSI"},
        {"LASI", "RASI", "SACR"},
        {"LASI", "RASI"},
        {"L_IAS", "R_IAS", "L_IPS", "R_IPS"},
        {"L_IAS", "R_IAS"}}},
      {J::kChest,
       J::kChest,
       {{"STRN", "T10"}, {"CLAV", "T10"}, {"STRN"}, {"T10"}, {"TV10", "SXS"}}},
      {J::kNeck, J::kNeck, {{"C7", "CLAV"}, {"C7"}, {"CLAV"}, {"CV7", "SJN"}}},
      {J::kHead,
       J::kHead,
       {{"LFHD", "RFHD", "LBHD", "RBHD"}, {"LFHD", "RFHD"}, {"LBHD", "RBHD"}}},
      {J::kLeftShoulder, J::kRightShoulder, {{"@SHO"}, {"@_SAA"}}},
      {J::kLeftElbow, J::kRightElbow, {{"@ELB"}, {"@_HLE", "@_HME"}}},
      {J::kLeftWrist,
       J::kRightWrist,
       {{"@WRA", "@WRB"}, {"@WRA"}, {"@WRB"}, {"@WRI"}, {"@_RSP", "@_USP"}}},
      {J::kLeftHip,
       J::kRightHip,
       {{"@ASI", "@PSI"}, {"@ASI", "SACR"}, {"@_FTC"}}},
      {J::kLeftKnee,
       J::kRightKnee,
       {{"@KNE", "@KNM"}, {"@KNE"}, {"@_FLE", "@_FME"}}},
      {J::kLeftAnkle,
       J::kRightAnkle,
       {{"@ANK", "@MED"}, {"@ANK"}, {"@_FAL", "@_TAM"}}},
      {J::kLeftToe, J::kRightToe, {{"@TOE"}, {"@_FM2"}, {"@_FM1", "@_FM5"}}},
  };
  return rules;
}

// Returns the missing joints (empty on success); *matched_any tells whether
// any joint was found (i.e. the data looks like one of the marker sets).
std::vector<std::string> MapAsMarkers(const std::vector<std::string>& names,
                                      SkeletonMap* map, bool* matched_any) {
  std::vector<std::string> labels;
  labels.reserve(names.size());
  for (const std::string& n : names) {
    std::string s = n;
    std::size_t cut = s.find_last_of(":|");
    if (cut != std::string::npos) s = s.substr(cut + 1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
    std::size_t b = 0;
    while (b < s.size() && s[b] == ' ') ++b;
    s = s.substr(b);
    for (char& c : s)
      c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    labels.push_back(s);
  }
  auto find = [&](const std::string& label) -> int {
    for (std::size_t i = 0; i < labels.size(); ++i)
      if (labels[i] == label) return static_cast<int>(i);
    return -1;
  };
  *matched_any = false;
  for (const MarkerRule& rule : MarkerRules()) {
    const bool sided = rule.left != rule.right;
    for (char side : {'L', 'R'}) {
      if (!sided && side == 'R') break;
      for (const auto& group : rule.groups) {
        std::vector<int> idx;
        for (std::string_view m : group) {
          std::string label(m);
          if (!label.empty() && label[0] == '@') label[0] = side;
          int i = find(label);
          if (i < 0) break;
          idx.push_back(i);
        }
        if (idx.size() == group.size()) {
          map->points[static_cast<int>(side == 'L' ? rule.left : rule.right)] =
              std::move(idx);
          *matched_any = true;
          break;
        }
      }
    }
  }
  std::vector<std::string> missing;
  for (int j = 0; j < kCanonicalJointCount; ++j) {
    if (map->points[j].empty()) missing.emplace_back(kJointNames[j]);
  }
  return missing;
}

std::string JoinNames(const std::vector<std::string>& v) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) out += ", ";
    out += v[i];
  }
  return out;
}

}  // namespace

std::string_view CanonicalJointName(CanonicalJoint joint) {
  const int j = static_cast<int>(joint);
  if (j < 0 || j >= kCanonicalJointCount) return "?";
  return kJointNames[j];
}

CanonicalJoint MirrorJoint(CanonicalJoint joint) {
  switch (joint) {
    case J::kLeftShoulder:
      return J::kRightShoulder;
    case J::kLeftElbow:
      return J::kRightElbow;
    case J::kLeftWrist:
      return J::kRightWrist;
    case J::kRightShoulder:
      return J::kLeftShoulder;
    case J::kRightElbow:
      return J::kLeftElbow;
    case J::kRightWrist:
      return J::kLeftWrist;
    case J::kLeftHip:
      return J::kRightHip;
    case J::kLeftKnee:
      return J::kRightKnee;
    case J::kLeftAnkle:
      return J::kRightAnkle;
    case J::kLeftToe:
      return J::kRightToe;
    case J::kRightHip:
      return J::kLeftHip;
    case J::kRightKnee:
      return J::kLeftKnee;
    case J::kRightAnkle:
      return J::kLeftAnkle;
    case J::kRightToe:
      return J::kLeftToe;
    default:
      return joint;
  }
}

const std::vector<std::pair<CanonicalJoint, CanonicalJoint>>& CanonicalBones() {
  static const std::vector<std::pair<J, J>> bones = {
      {J::kPelvis, J::kChest},
      {J::kChest, J::kNeck},
      {J::kNeck, J::kHead},
      {J::kNeck, J::kLeftShoulder},
      {J::kLeftShoulder, J::kLeftElbow},
      {J::kLeftElbow, J::kLeftWrist},
      {J::kNeck, J::kRightShoulder},
      {J::kRightShoulder, J::kRightElbow},
      {J::kRightElbow, J::kRightWrist},
      {J::kPelvis, J::kLeftHip},
      {J::kLeftHip, J::kLeftKnee},
      {J::kLeftKnee, J::kLeftAnkle},
      {J::kLeftAnkle, J::kLeftToe},
      {J::kPelvis, J::kRightHip},
      {J::kRightHip, J::kRightKnee},
      {J::kRightKnee, J::kRightAnkle},
      {J::kRightAnkle, J::kRightToe},
  };
  return bones;
}

std::string SkeletonMap::Describe(
    const std::vector<std::string>& point_names) const {
  std::string out;
  for (int j = 0; j < kCanonicalJointCount; ++j) {
    if (j) out += ' ';
    out += kJointNames[j];
    out += '=';
    for (std::size_t k = 0; k < points[j].size(); ++k) {
      if (k) out += '+';
      const int i = points[j][k];
      out += (i >= 0 && static_cast<std::size_t>(i) < point_names.size())
                 ? point_names[i]
                 : "#" + std::to_string(i);
    }
  }
  return out;
}

Result<SkeletonMap> MapSkeleton(const std::vector<std::string>& point_names) {
  if (point_names.empty()) {
    return Status::InvalidArgument(
        "cannot map the points onto the canonical body: the take has no "
        "points");
  }
  SkeletonMap skeleton;
  skeleton.source = SkeletonMap::Source::kSkeleton;
  std::vector<std::string> missing_skeleton =
      MapAsSkeleton(point_names, &skeleton);
  if (missing_skeleton.empty()) return skeleton;

  SkeletonMap markers;
  markers.source = SkeletonMap::Source::kMarkers;
  bool matched_any = false;
  std::vector<std::string> missing_markers =
      MapAsMarkers(point_names, &markers, &matched_any);
  if (missing_markers.empty()) return markers;

  std::string msg =
      "cannot map the points onto the canonical body: no joint for " +
      JoinNames(missing_skeleton) + " (as a skeleton)";
  if (matched_any) {
    msg += "; no markers for " + JoinNames(missing_markers) +
           " (as Plug-in Gait/ISB markers)";
  }
  return Status::InvalidArgument(msg);
}

}  // namespace kinesphere
