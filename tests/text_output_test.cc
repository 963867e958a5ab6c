#include "util/text_output.h"

#include <gtest/gtest.h>

#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "kinesphere/pose_search.h"
#include "kinesphere/query.h"
#include "util/json_writer.h"

namespace kinesphere::internal {
namespace {

TEST(TextOutput, DisplayWidthCountsColumnsNotBytes) {
  EXPECT_EQ(DisplayWidth(""), 0u);
  EXPECT_EQ(DisplayWidth("hagoromo.bvh"), 12u);
  EXPECT_EQ(DisplayWidth("\xE7\xBE\xBD\xE8\xA1\xA3"), 4u);  // 羽衣: 6 bytes
  EXPECT_EQ(DisplayWidth("\xE3\x81\xAE"), 2u);              // の (kana)
  EXPECT_EQ(DisplayWidth("\xEC\x9D\xB4"), 2u);              // 이 (Hangul)
  EXPECT_EQ(DisplayWidth("\xEF\xBC\xA1"), 2u);              // Ａ (fullwidth)
  EXPECT_EQ(DisplayWidth("\xF0\x9F\x92\x83"), 2u);          // 💃
  EXPECT_EQ(DisplayWidth("e\xCC\x81"), 1u);                 // e + combining
  EXPECT_EQ(DisplayWidth("caf\xC3\xA9"), 4u);               // café
  EXPECT_EQ(DisplayWidth("\xFF\xFE"), 2u);                  // not UTF-8
  EXPECT_EQ(DisplayWidth("a\xE7\xBE"), 3u);                 // cut short
}

// Issue 19, polish: "1 performances", "1 frames at 30.00 fps".
TEST(TextOutput, CountSaysOneInTheSingular) {
  EXPECT_EQ(Count(1, "performance"), "1 performance");
  EXPECT_EQ(Count(0, "performance"), "0 performances");
  EXPECT_EQ(Count(2, "frame"), "2 frames");
  EXPECT_EQ(Count(1, "copy", "copies"), "1 copy");
  EXPECT_EQ(Count(7, "copy", "copies"), "7 copies");
  EXPECT_EQ(Count(-1, "frame"), "-1 frames");
}

// One rate and one duration for one take everywhere: frames / fps
// seconds (compare said (frames - 1) / fps: 32.48 s where list said
// 32.50 s), the rate without trailing zeros.
TEST(TextOutput, FpsAndDurationAreWrittenOneWay) {
  EXPECT_EQ(FpsText(30), "30");
  EXPECT_EQ(FpsText(120.0), "120");
  EXPECT_EQ(FpsText(29.97), "29.97");
  EXPECT_EQ(FpsText(107.5268783569336), "107.527");
  EXPECT_EQ(FpsText(25.000001907348633), "25");
  EXPECT_EQ(FpsText(1000), "1000");
  EXPECT_EQ(FpsText(0.5), "0.5");
  EXPECT_EQ(FpsText(std::numeric_limits<double>::quiet_NaN()), "-");
  EXPECT_EQ(DurationText(3250, 100), "32.50");
  EXPECT_EQ(DurationText(128, 30), "4.27");
  EXPECT_EQ(DurationText(1, 100), "0.01");
  EXPECT_EQ(DurationText(10, 0), "-");
}

// Columns after a CJK path were shifted left by a third of its bytes.
TEST(TextOutput, RegressionPrintTableLinesUpWideCharacters) {
  std::ostringstream out;
  PrintTable(out, {"path", "frames"},
             {{"/a/\xE7\xBE\xBD\xE8\xA1\xA3.bvh", "240"},  // /a/羽衣.bvh
              {"/a/hagoromo.bvh", "12"}},
             {false, true});
  std::istringstream in(out.str());
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  ASSERT_EQ(lines.size(), 4u);
  for (const std::string& l : lines)
    EXPECT_EQ(DisplayWidth(l), DisplayWidth(lines[0])) << out.str();
  EXPECT_EQ(lines[2], "/a/\xE7\xBE\xBD\xE8\xA1\xA3.bvh         240");
  EXPECT_EQ(lines[3], "/a/hagoromo.bvh      12");
}

// PrintJson's text of a document.
std::string Printed(const nlohmann::json& j) {
  std::ostringstream out;
  PrintJson(out, j);
  return out.str();
}

// Strings and numbers that JSON writers get wrong: escapes, control
// characters, UTF-8 (valid, invalid, cut short, DEL), and doubles from
// zero and negative zero to the extremes and NaN.
const std::vector<std::string> kAwkwardStrings = {
    "",
    "plain /path/take_01.bvh",
    "quote \" and backslash \\",
    "tab\tnew\nline\rcr\b\f",
    std::string("nul\0byte", 8),
    "\x01\x1f\x7f",
    "\xE7\xBE\xBD\xE8\xA1\xA3.bvh",  // 羽衣
    "\xF0\x9F\x92\x83",              // 💃
    "\xFF\xFE bad",
    "cut \xE7\xBE",
    "<script>alert(1)</script>.bvh"};
const std::vector<double> kAwkwardDoubles = {
    0.0,
    -0.0,
    1.0,
    0.1,
    2.3,
    1.0 / 3,
    -7.25,
    1e-300,
    1e300,
    123456789.125,
    0.9641234874725342,
    std::numeric_limits<double>::quiet_NaN(),
    std::numeric_limits<double>::infinity(),
    5e-324};

// JsonWriter writes what dumping the same nlohmann document writes.
TEST(TextOutput, JsonWriterWritesWhatPrintJsonWrites) {
  JsonWriter w;
  nlohmann::json j = nlohmann::json::object();
  w.BeginObject();
  w.Key("a_empty_array").BeginArray().EndArray();
  j["a_empty_array"] = nlohmann::json::array();
  w.Key("b_empty_object").BeginObject().EndObject();
  j["b_empty_object"] = nlohmann::json::object();
  w.Key("c_doubles").BeginArray();
  j["c_doubles"] = nlohmann::json::array();
  for (double d : kAwkwardDoubles) {
    w.Double(d);
    j["c_doubles"].push_back(d);
  }
  w.EndArray();
  w.Key("d_ints").Ints({0, -1, 42, std::numeric_limits<std::int64_t>::max(),
                        std::numeric_limits<std::int64_t>::min()});
  j["d_ints"] = {0, -1, 42, std::numeric_limits<std::int64_t>::max(),
                 std::numeric_limits<std::int64_t>::min()};
  w.Key("e_strings").Strings(kAwkwardStrings);
  j["e_strings"] = kAwkwardStrings;
  w.Key("f_nested").BeginArray();
  w.BeginObject().Key("x").Bool(true).Key("y").Bool(false).EndObject();
  w.BeginArray().BeginArray().EndArray().Int(1).EndArray();
  w.EndArray();
  j["f_nested"] = {{{"x", true}, {"y", false}}, {nlohmann::json::array(), 1}};
  w.EndObject();
  EXPECT_EQ(w.Take(), Printed(j));
  JsonWriter empty;
  empty.BeginObject().EndObject();
  EXPECT_EQ(empty.Take(), Printed(nlohmann::json::object()));
}

// PoseAnswerJson and SimilarAnswerJson (written directly) are the text of
// the documents they stood for when built with nlohmann (the JSON of
// kinesphere-query pose/similar and of the server's /api/.../similar).
// A performance's metadata as the documents carry it: tags as an array.
nlohmann::json MetaJson(const Metadata& m) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [k, v] : m)
    j[k] = k == "tags" ? nlohmann::json(SplitTags(v)) : nlohmann::json(v);
  return j;
}

TEST(TextOutput, PoseAndSimilarJsonAreTheDocumentsDumped) {
  using nlohmann::json;
  for (std::size_t t = 0; t < kAwkwardStrings.size(); ++t) {
    const std::string& text = kAwkwardStrings[t];
    const double x = kAwkwardDoubles[t % kAwkwardDoubles.size()];
    PoseAnswer a;
    a.query = text;
    a.self = {3, 5};
    a.form = t % 2 ? PoseForm::kSingle : PoseForm::kContext;
    a.descriptor_version = 2;
    a.searched = 1234;
    a.exact = t % 2;
    a.centred = t % 3 == 0;
    a.match_radius = x;
    a.far_beyond = 2.3;
    if (t % 2) {  // a metadata filter (--where/--tag)
      a.filter = text;
      a.filter_performances = 3;
    }
    a.notes = t % 3 ? std::vector<std::string>{text, "note"}
                    : std::vector<std::string>{};
    for (int r = 0; r < static_cast<int>(t % 3); ++r) {
      PoseMatch m;
      m.performance_id = 7 + r;
      m.path = text;
      if (r == 0) m.metadata = {{"performer", text}, {"tags", "a;b"}};
      m.keyframe_id = 100 + r;
      m.frame = 12;
      m.time_s = x;
      m.distance = 0.9641234874725342 * r;
      m.mirrored = r % 2;
      m.far = !m.mirrored;
      m.matches = r;
      if (r == 1) m.same_recording = {text, "/copy.bvh"};
      a.results.push_back(m);
    }
    PoseQueryOptions o;
    o.n = 10 + static_cast<int>(t);
    o.mirror = t % 2;
    o.exclude_self = t % 3 == 0;
    o.all_extrema = t % 4 == 0;
    json results = json::array();
    for (const PoseMatch& m : a.results)
      results.push_back(
          {{"performance",
            {{"id", m.performance_id},
             {"metadata", MetaJson(m.metadata)},
             {"path", m.path}}},
           {"keyframe",
            {{"id", m.keyframe_id}, {"frame", m.frame}, {"time_s", m.time_s}}},
           {"distance", m.distance},
           {"mirrored", m.mirrored},
           {"far", m.far},
           {"match_count", m.matches},
           {"same_recording", m.same_recording}});
    json query = {{"pose", a.query},
                  {"form", std::string(PoseFormName(a.form))},
                  {"descriptor_version", a.descriptor_version},
                  {"centred", a.centred},
                  {"n", o.n},
                  {"exclude_self", o.exclude_self},
                  {"mirror", o.mirror},
                  {"all_extrema", o.all_extrema},
                  {"exact", a.exact},
                  {"match_radius", a.match_radius},
                  {"far_beyond", a.far_beyond},
                  {"searched_keyframe_count", a.searched},
                  {"self_performances", a.self},
                  {"notes", a.notes}};
    const auto add_filter = [](json* q, const std::string& f, int kept) {
      (*q)["filter"] = f.empty() ? json(nullptr) : json(f);
      if (!f.empty()) (*q)["filter_performance_count"] = kept;
    };
    add_filter(&query, a.filter, a.filter_performances);
    EXPECT_EQ(PoseAnswerJson(a, o),
              Printed(json{{"query", query}, {"results", results}}))
        << t;

    SimilarAnswer s;
    s.query = text;
    s.query_id = 9;
    s.query_path = text;
    s.self = {9};
    s.query_keyframes = 4;
    s.far_beyond = 2.3;
    s.descriptor_version = 2;
    s.centred = t % 2 == 0;
    s.notes = a.notes;
    s.filter = a.filter;
    s.filter_performances = 2;
    for (int r = 0; r < static_cast<int>(t % 3); ++r) {
      SimilarMatch m;
      m.performance_id = 20 + r;
      m.path = text;
      m.score = x;
      m.votes = r;
      m.far = r % 2;
      if (r != 1) m.movement_score = 0.25 * r + x;
      for (int k = 0; k < r + 1; ++k)
        m.matched.push_back({k, 300 + k, 2 * k, 0.5 * k});
      if (r == 1) m.same_recording = {"/copy.bvh"};
      s.results.push_back(m);
    }
    for (bool file : {false, true}) {
      SimilarOptions so;
      so.n = 3;
      if (file) so.file = text;
      json sresults = json::array();
      for (const SimilarMatch& m : s.results) {
        json matched = json::array();
        for (const MatchedKeyframe& k : m.matched)
          matched.push_back({{"query_frame", k.query_frame},
                             {"keyframe_id", k.keyframe_id},
                             {"frame", k.frame},
                             {"distance", k.distance}});
        sresults.push_back(
            {{"performance",
              {{"id", m.performance_id},
               {"metadata", MetaJson(m.metadata)},
               {"path", m.path}}},
             {"score", m.score},
             {"vote_count", m.votes},
             {"far", m.far},
             {"matched_keyframes", matched},
             {"movement_score",
              m.movement_score ? json(*m.movement_score) : json(nullptr)},
             {"same_recording", m.same_recording}});
      }
      json squery = {{"keyframe_count", s.query_keyframes},
                     {"form", std::string(PoseFormName(s.form))},
                     {"descriptor_version", s.descriptor_version},
                     {"centred", s.centred},
                     {"n", so.n},
                     {"far_beyond", s.far_beyond},
                     {"self_performances", s.self},
                     {"notes", s.notes}};
      add_filter(&squery, s.filter, s.filter_performances);
      if (so.file.empty())
        squery["performance"] = {{"id", s.query_id},
                                 {"metadata", MetaJson(s.query_metadata)},
                                 {"path", s.query_path}};
      else
        squery["file"] = so.file;
      EXPECT_EQ(SimilarAnswerJson(s, so),
                Printed(json{{"query", squery}, {"results", sresults}}))
          << t << " " << file;
    }
  }
}

// Regression (issue 24.8): raw ESC bytes of a path or a manifest value
// reached the CSV output.
TEST(TextOutput, RegressionCsvControlBytesAreWrittenAsEscapes) {
  EXPECT_EQ(CsvField("a\x1b[31mred"), "a\\x1b[31mred");
  EXPECT_EQ(CsvField("x\x7f\x01"), "x\\x7f\\x01");
  EXPECT_EQ(CsvField("two\nlines,\ttab"), "\"two\nlines,\ttab\"");
  EXPECT_EQ(CsvField("plain"), "plain");
}

}  // namespace
}  // namespace kinesphere::internal
