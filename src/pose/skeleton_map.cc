// MapSkeleton: point names -> canonical body (see descriptor.h for the rules).
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "kinesphere/descriptor.h"
#include "pose/skeleton_map_internal.h"
#include "util/text_util.h"

namespace kinesphere {
namespace {

using J = CanonicalJoint;

constexpr std::string_view kJointNames[kCanonicalJointCount] = {
    "pelvis",  "chest",      "neck",    "head",    "l_shoulder", "l_elbow",
    "l_wrist", "r_shoulder", "r_elbow", "r_wrist", "l_hip",      "l_knee",
    "l_ankle", "l_toe",      "r_hip",   "r_knee",  "r_ankle",    "r_toe"};

bool EndsWithNoCase(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() &&
         internal::EqualsIgnoreCase(s.substr(s.size() - suffix.size()), suffix);
}

bool StartsWithNoCase(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() &&
         internal::EqualsIgnoreCase(s.substr(0, prefix.size()), prefix);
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
    std::string lt = internal::ToLower(t);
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
    return FindPoint(side, base, false);
  }
  // First End Site with this side and base.
  std::optional<int> FindEnd(char side, std::string_view base) const {
    return FindPoint(side, base, true);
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
  std::optional<int> FindPoint(char side, std::string_view base,
                               bool end_site) const {
    for (std::size_t i = 0; i < parsed_.size(); ++i) {
      if (parsed_[i].end_site == end_site && parsed_[i].side == side &&
          parsed_[i].base == base) {
        return static_cast<int>(i);
      }
    }
    return std::nullopt;
  }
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

// ---------------------------------------------------------------------------
// Marker sets. Each canonical joint is a weighted combination of marker
// positions (weights summing to 1): plain groups are centroids; the derived
// and estimated joints below are affine combinations of other joints. The
// combination is stored in SkeletonMap::points as integer multiplicities (see
// descriptor.h): index i repeated k times adds k*p_i, the entry -1-i repeated k
// times subtracts k*p_i, and the joint is the sum divided by the net count.

using Weights = std::vector<std::pair<int, double>>;  // (point, weight)

// Adds weight w to point i in *to.
void AddWeight(int i, double w, Weights* to) {
  for (auto& [j, v] : *to) {
    if (j == i) {
      v += w;
      return;
    }
  }
  to->emplace_back(i, w);
}

void AddScaled(const Weights& from, double scale, Weights* to) {
  for (const auto& [i, w] : from) AddWeight(i, scale * w, to);
}

// Integer multiplicities for `w` (weights summing to 1): the smallest
// denominator up to 2520 that makes every weight an integer.
std::vector<int> ToPointList(const Weights& w) {
  for (int d = 1; d <= 2520; ++d) {
    bool integral = true;
    for (const auto& [i, v] : w) {
      const double k = v * d;
      if (std::abs(k - std::round(k)) > 1e-6) {
        integral = false;
        break;
      }
    }
    if (!integral) continue;
    std::vector<int> out;
    for (const auto& [i, v] : w) {
      const long k = std::lround(v * d);
      for (long n = 0; n < std::abs(k); ++n) out.push_back(k > 0 ? i : -1 - i);
    }
    return out;
  }
  return {};  // not reached for the combinations built here
}

// One alternative for a joint: every pattern must match at least one marker;
// the joint is the centroid of all matched markers (duplicates included),
// or, when `weights` is set, sum(weights[k] * centroid of pattern k) (an
// estimate; the weights sum to 1).
struct MarkerGroup {
  MarkerGroup(std::initializer_list<std::string_view> p,
              std::vector<double> w = {})
      : patterns(p), weights(std::move(w)) {}
  std::vector<std::string_view> patterns;
  std::vector<double> weights;
};

// Alternatives per canonical joint, tried in order; in sided rules "@" stands
// for the side letter (L/R) and "%" for the side word (LEFT/RIGHT). Labels
// are compared upper-case, without their "Subject:" prefix and "#2"
// duplicate suffix. The table is documented in descriptor.h.
struct MarkerRule {
  J left;
  J right;  // == left for centre joints
  std::vector<MarkerGroup> groups;
};

const std::vector<MarkerRule>& MarkerRules() {
  static const std::vector<MarkerRule> rules = {
      {J::kPelvis,
       J::kPelvis,
       {{{"LASI", "RASI", "LPSI", "RPSI"}},
        {{"LASI", "RASI", "SACR"}},
        {{"LASI", "RASI", "VSAC"}},
        {{"L_IAS", "R_IAS", "L_IPS", "R_IPS"}},
        {{"PLEFTASI", "PRIGHTASI", "PSACRUM"}},
        {{"LASIS", "RASIS", "LPSIS", "RPSIS"}},
        {{"PELV"}},
        {{"LHIP", "RHIP"}},
        {{"LASI", "RASI"}},
        {{"L_IAS", "R_IAS"}}}},
      {J::kChest,
       J::kChest,
       {{{"STRN", "T10"}},
        {{"CLAV", "T10"}},
        {{"STRN"}},
        {{"T10"}},
        {{"TV10", "SXS"}},
        {{"PPX", "PT8SPINALPROCESS"}},
        {{"LTSP", "UTSP"}}}},
      {J::kNeck,
       J::kNeck,
       {{{"C7", "CLAV"}},
        {{"C7"}},
        {{"CLAV"}},
        {{"CV7", "SJN"}},
        {{"PC7SPINALPROCESS", "PIJ"}},
        {{"NECK"}}}},
      {J::kHead,
       J::kHead,
       {{{"LFHD", "RFHD", "LBHD", "RBHD"}},
        {{"LFHD", "RFHD"}},
        {{"LBHD", "RBHD"}},
        {{"PLEFTAURICULARIS", "PRIGHTAURICULARIS", "PBACKOFHEAD",
          "PTOPOFHEAD"}},
        {{"HEAD"}}}},
      // ART's "LSHO" is the clavicle segment; its shoulder is "LUAR".
      {J::kLeftShoulder,
       J::kRightShoulder,
       {{{"@UAR"}}, {{"@SHO"}}, {{"@_SAA"}}, {{"P%ACROMION"}}}},
      {J::kLeftElbow,
       J::kRightElbow,
       {{{"@ELB"}},
        {{"@_HLE", "@_HME"}},
        {{"P%ARMLATEPICONDYLE", "P%ARMMEDEPICONDYLE"}},
        {{"@LAR"}}}},
      {J::kLeftWrist,
       J::kRightWrist,
       {{{"@WRA", "@WRB"}},
        {{"@WRA"}},
        {{"@WRB"}},
        {{"@WRI"}},
        {{"@_RSP", "@_USP"}},
        {{"@_RSP", "@_UHE"}},
        {{"@_RSP"}},
        {{"P%RADIALSTYLOID", "P%ULNARSTYLOID"}},
        {{"@HAN"}}}},
      {J::kLeftHip,
       J::kRightHip,
       {{{"@ASI", "@PSI"}},
        {{"@ASI", "SACR"}},
        {{"@ASI", "VSAC"}},
        {{"@_FTC"}},
        {{"P%GREATERTROCHANTER"}},
        {{"@ULE"}},
        {{"@HIP"}},
        {{"@ASI"}}}},
      {J::kLeftKnee,
       J::kRightKnee,
       {{{"@KNE", "@KNM"}},
        {{"@KNE"}},
        {{"@_FLE", "@_FME"}},
        {{"P%KNEELATEPICONDYLE", "P%KNEEMEDEPICONDYLE"}},
        {{"@LLE"}}}},
      {J::kLeftAnkle,
       J::kRightAnkle,
       {{{"@ANK", "@MED"}},
        {{"@ANK"}},
        {{"@_FAL", "@_TAM"}},
        {{"P%LATMALLEOLUS", "P%MEDMALLEOLUS"}},
        {{"@FOO"}}}},
      // ART has no toe segment: the ball of the foot is estimated 140 mm
      // ahead of and 60 mm below the foot segment's origin, along the
      // segment's axes (its *Y / *Z axis points lie 20 mm from the origin
      // along local +y, which points backwards, and local +z, up):
      // FOO + 7 (FOO - FOOY) - 3 (FOOZ - FOO).
      {J::kLeftToe,
       J::kRightToe,
       {{{"@TOE"}},
        {{"@_FM2"}},
        {{"@_FM1", "@_FM5"}},
        {{"P%FIRSTMETATARSAL", "P%FIFTHMETATARSAL"}},
        {{"P%TOE"}},
        {{"@FOO", "@FOOY", "@FOOZ"}, {11, -7, -3}}}},
  };
  return rules;
}

// Trunk-length fraction of the estimated head above the neck (see
// descriptor.h): head = neck + kHeadFraction * (neck - pelvis).
constexpr double kHeadFraction = 1.0 / 3.0;

// The lookup keys of a marker label: upper case, without any prefix up to the
// last ':' or '|' and without a "#<n>" duplicate suffix; a side suffix
// ("ASIS_L", "ASISl", "ASIS.R") also gives the prefixed forms "LASIS" and
// "L_ASIS".
std::vector<std::string> MarkerKeys(const std::string& name) {
  std::string s = name;
  std::size_t cut = s.find_last_of(":|");
  if (cut != std::string::npos) s = s.substr(cut + 1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
  std::size_t b = 0;
  while (b < s.size() && s[b] == ' ') ++b;
  s = s.substr(b);
  std::size_t hash = s.rfind('#');
  if (hash != std::string::npos && hash > 0 && hash + 1 < s.size() &&
      std::all_of(s.begin() + hash + 1, s.end(), [](char c) {
        return std::isdigit(static_cast<unsigned char>(c));
      })) {
    s.resize(hash);
  }
  std::string upper = s;
  for (char& c : upper)
    c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  std::vector<std::string> keys = {upper};
  // Side suffixes.
  char side = 0;
  std::string stem;
  if (s.size() >= 4 && (s[s.size() - 2] == '_' || s[s.size() - 2] == '.' ||
                        s[s.size() - 2] == '-')) {
    const char c =
        static_cast<char>(std::toupper(static_cast<unsigned char>(s.back())));
    if (c == 'L' || c == 'R') {
      side = c;
      stem = upper.substr(0, upper.size() - 2);
    }
  } else if (s.size() >= 3 && (s.back() == 'l' || s.back() == 'r') &&
             std::isupper(static_cast<unsigned char>(s[s.size() - 2]))) {
    side = s.back() == 'l' ? 'L' : 'R';  // "ASISl" (pyomeca)
    stem = upper.substr(0, upper.size() - 1);
  }
  if (side != 0) {
    keys.push_back(side + stem);
    keys.push_back(std::string(1, side) + "_" + stem);
  }
  return keys;
}

std::vector<std::string> FinishMarkerJoints(
    std::array<Weights, kCanonicalJointCount>* all, SkeletonMap* map);

// Returns the missing joints (empty on success); *matched_any tells whether
// any joint was found (i.e. the data looks like one of the marker sets).
std::vector<std::string> MapAsMarkers(const std::vector<std::string>& names,
                                      SkeletonMap* map, bool* matched_any) {
  std::vector<std::vector<std::string>> keys;
  keys.reserve(names.size());
  for (const std::string& n : names) keys.push_back(MarkerKeys(n));
  auto find_all = [&](const std::string& key) {
    std::vector<int> out;
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (std::find(keys[i].begin(), keys[i].end(), key) != keys[i].end())
        out.push_back(static_cast<int>(i));
    }
    return out;
  };
  std::array<Weights, kCanonicalJointCount> joints;
  *matched_any = false;
  for (const MarkerRule& rule : MarkerRules()) {
    const bool sided = rule.left != rule.right;
    for (char side : {'L', 'R'}) {
      if (!sided && side == 'R') break;
      for (const MarkerGroup& group : rule.groups) {
        std::vector<std::vector<int>> found;
        for (std::string_view m : group.patterns) {
          std::string label;
          for (char c : m) {
            if (c == '@')
              label += side;
            else if (c == '%')
              label += side == 'L' ? "LEFT" : "RIGHT";
            else
              label += c;
          }
          found.push_back(find_all(label));
          if (found.back().empty()) break;
        }
        if (found.empty() || found.size() != group.patterns.size() ||
            found.back().empty()) {
          continue;
        }
        Weights w;
        if (group.weights.empty()) {
          std::size_t n = 0;
          for (const auto& f : found) n += f.size();
          for (const auto& f : found)
            for (int i : f) AddWeight(i, 1.0 / n, &w);
        } else {
          for (std::size_t k = 0; k < found.size(); ++k)
            for (int i : found[k])
              AddWeight(i, group.weights[k] / found[k].size(), &w);
        }
        joints[static_cast<int>(side == 'L' ? rule.left : rule.right)] =
            std::move(w);
        *matched_any = true;
        break;
      }
    }
  }
  return FinishMarkerJoints(&joints, map);
}

// Derives the joints a marker set lacks (neck, chest, an estimated head)
// and writes the joints into `map`; returns the missing joints' names.
std::vector<std::string> FinishMarkerJoints(
    std::array<Weights, kCanonicalJointCount>* all, SkeletonMap* map) {
  std::array<Weights, kCanonicalJointCount>& joints = *all;
  auto has = [&](J j) { return !joints[static_cast<int>(j)].empty(); };
  auto get = [&](J j) -> const Weights& { return joints[static_cast<int>(j)]; };
  // Derived joints: neck = the shoulders' midpoint; chest = the midpoint of
  // neck and pelvis.
  if (!has(J::kNeck) && has(J::kLeftShoulder) && has(J::kRightShoulder)) {
    Weights w;
    AddScaled(get(J::kLeftShoulder), 0.5, &w);
    AddScaled(get(J::kRightShoulder), 0.5, &w);
    joints[static_cast<int>(J::kNeck)] = w;
  }
  if (!has(J::kChest) && has(J::kNeck) && has(J::kPelvis)) {
    Weights w;
    AddScaled(get(J::kNeck), 0.5, &w);
    AddScaled(get(J::kPelvis), 0.5, &w);
    joints[static_cast<int>(J::kChest)] = w;
  }
  // Estimated head: above the neck along the trunk.
  if (!has(J::kHead) && has(J::kNeck) && has(J::kPelvis)) {
    Weights w;
    AddScaled(get(J::kNeck), 1 + kHeadFraction, &w);
    AddScaled(get(J::kPelvis), -kHeadFraction, &w);
    joints[static_cast<int>(J::kHead)] = w;
  }
  std::vector<std::string> missing;
  for (int j = 0; j < kCanonicalJointCount; ++j) {
    if (joints[j].empty()) {
      missing.emplace_back(kJointNames[j]);
    } else {
      map->points[j] = ToPointList(joints[j]);
    }
  }
  return missing;
}

// Whether a map missing some joints still describes a body: at most
// kMaxMissingBones bones touch a missing joint, and both hips or both
// shoulders are there (the heading).
bool PartialMapUsable(const SkeletonMap& m) {
  const auto has = [&](J j) { return !m.points[static_cast<int>(j)].empty(); };
  int missing = 0;
  for (const auto& [parent, child] : CanonicalBones())
    if (!has(parent) || !has(child)) ++missing;
  return missing <= kMaxMissingBones &&
         ((has(J::kLeftHip) && has(J::kRightHip)) ||
          (has(J::kLeftShoulder) && has(J::kRightShoulder)));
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

std::string SkeletonMap::DescribeJoint(
    CanonicalJoint joint, const std::vector<std::string>& point_names) const {
  auto name = [&](int i) {
    return (i >= 0 && static_cast<std::size_t>(i) < point_names.size())
               ? point_names[i]
               : "#" + std::to_string(i);
  };
  std::string out;
  {
    const std::vector<int>& list = points[static_cast<int>(joint)];
    if (list.empty()) return "-";
    bool plain = true;  // distinct, non-negative indices: a centroid
    bool estimated = false;
    for (std::size_t k = 0; k < list.size(); ++k) {
      if (list[k] < 0) estimated = true;
      for (std::size_t l = 0; l < k; ++l)
        if (list[l] == list[k]) plain = false;
    }
    if (plain && !estimated) {
      for (std::size_t k = 0; k < list.size(); ++k) {
        if (k) out += '+';
        out += name(list[k]);
      }
      return out;
    }
    // A weighted combination: "(6*LSHO+6*RSHO-LASI-RASI-SACR)/9".
    std::vector<std::pair<int, int>> counts;  // (point, signed multiplicity)
    int net = 0;
    for (int p : list) {
      const int i = p >= 0 ? p : -1 - p;
      const int w = p >= 0 ? 1 : -1;
      net += w;
      auto it = std::find_if(counts.begin(), counts.end(),
                             [&](const auto& c) { return c.first == i; });
      if (it == counts.end())
        counts.emplace_back(i, w);
      else
        it->second += w;
    }
    out += '(';
    bool first = true;
    for (const auto& [i, w] : counts) {
      if (w == 0) continue;
      if (w < 0)
        out += '-';
      else if (!first)
        out += '+';
      if (std::abs(w) != 1) out += std::to_string(std::abs(w)) + "*";
      out += name(i);
      first = false;
    }
    out += ')';
    if (net != 1) out += "/" + std::to_string(net);
    if (estimated) out += "[estimated]";
  }
  return out;
}

std::string SkeletonMap::Describe(
    const std::vector<std::string>& point_names) const {
  std::string out;
  for (int j = 0; j < kCanonicalJointCount; ++j) {
    if (j) out += ' ';
    out += kJointNames[j];
    out += '=';
    out += DescribeJoint(static_cast<CanonicalJoint>(j), point_names);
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
  // Partial readings: the one missing fewer joints first.
  const bool skeleton_first = missing_skeleton.size() <= missing_markers.size();
  for (int pass = 0; pass < 2; ++pass) {
    const bool use_skeleton = (pass == 0) == skeleton_first;
    const SkeletonMap& m = use_skeleton ? skeleton : markers;
    if (!use_skeleton && !matched_any) continue;
    if (PartialMapUsable(m)) return m;
  }

  // Name the missing joints of the reading(s) that found the most.
  const bool report_markers =
      matched_any && missing_markers.size() <= missing_skeleton.size();
  const bool report_skeleton =
      !report_markers || missing_skeleton.size() <= missing_markers.size();
  std::string msg = "cannot map the points onto the canonical body: ";
  if (report_skeleton) {
    msg += "no joint for " + JoinNames(missing_skeleton) + " (as a skeleton)";
  }
  if (report_markers) {
    if (report_skeleton) msg += "; ";
    msg += "no markers for " + JoinNames(missing_markers) +
           " (as markers: Plug-in Gait, Motion Analysis, ISB, Xsens MVN, "
           "ART)";
  }
  return Status::InvalidArgument(msg);
}

}  // namespace kinesphere

namespace kinesphere {
namespace {

int FormedBones(const SkeletonMap& m) {
  int n = 0;
  for (const auto& [parent, child] : CanonicalBones())
    n += !m.points[static_cast<int>(parent)].empty() &&
         !m.points[static_cast<int>(child)].empty();
  return n;
}

bool HasHeading(const SkeletonMap& m) {
  const auto has = [&](CanonicalJoint j) {
    return !m.points[static_cast<int>(j)].empty();
  };
  return (has(CanonicalJoint::kLeftHip) && has(CanonicalJoint::kRightHip)) ||
         (has(CanonicalJoint::kLeftShoulder) &&
          has(CanonicalJoint::kRightShoulder));
}

}  // namespace

const std::vector<std::string>& AcceptedJointNames() {
  static const std::vector<std::string> names = {
      "Hips",        "Spine1",    "Neck",        "Head",         "LeftArm",
      "LeftForeArm", "LeftHand",  "RightArm",    "RightForeArm", "RightHand",
      "LeftUpLeg",   "LeftLeg",   "LeftFoot",    "LeftToeBase",  "RightUpLeg",
      "RightLeg",    "RightFoot", "RightToeBase"};
  return names;
}

Result<SkeletonMap> MapPartialSkeleton(const std::vector<std::string>& names,
                                       std::vector<std::string>* unused) {
  Result<SkeletonMap> whole = MapSkeleton(names);
  if (whole.ok() || names.empty()) return whole;
  SkeletonMap skeleton, markers;
  skeleton.source = SkeletonMap::Source::kSkeleton;
  markers.source = SkeletonMap::Source::kMarkers;
  MapAsSkeleton(names, &skeleton);
  bool matched_any = false;
  MapAsMarkers(names, &markers, &matched_any);
  const SkeletonMap& best =
      FormedBones(markers) > FormedBones(skeleton) ? markers : skeleton;
  if (FormedBones(best) == 0) return whole.status();
  if (!HasHeading(best))
    return Status::InvalidArgument(
        "the pose has no heading: give both hips or both shoulders (the "
        "joints that say which way the body faces)");
  if (unused) {
    std::vector<bool> used(names.size(), false);
    for (const std::vector<int>& list : best.points)
      for (int e : list) used[e >= 0 ? e : -1 - e] = true;
    for (std::size_t i = 0; i < names.size(); ++i)
      if (!used[i]) unused->push_back(names[i]);
  }
  return best;
}

}  // namespace kinesphere

namespace kinesphere::internal {

std::vector<std::string> MarkerLabelKeys(const std::string& label) {
  return MarkerKeys(label);
}

std::vector<std::string> FinishMarkerMap(
    std::array<JointWeights, kCanonicalJointCount>* joints, SkeletonMap* map) {
  return FinishMarkerJoints(joints, map);
}

bool UsablePartialMap(const SkeletonMap& map) { return PartialMapUsable(map); }

}  // namespace kinesphere::internal
