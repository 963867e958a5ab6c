// Tests of `kinesphere-query curve` (src/query/curve.cc): the per-frame
// export of a take's volume curve from the catalog and from a file, in
// JSON, CSV and a table, and what it says of a take it cannot export.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/query.h"
#include "kinesphere/read.h"
#include "kinesphere/take.h"
#include "synth/synth.h"
#include "test_support.h"

namespace kinesphere {
namespace {

using nlohmann::json;
using testing::TempDir;

// One synthetic take written to a file and put in a catalog at that path.
struct CurveArchive {
  TempDir dir;
  std::string db = dir.file("c.db");
  std::string file = dir.file("take.bvh");
  IndexedTake take;
  std::int64_t id = 0;
  explicit CurveArchive(int frames = 300) {
    synth::SynthOptions so;
    so.frames = frames;
    so.fps = 60;
    so.period_frames = 40;
    testing::WriteFile(file, synth::SynthesizeBvh(so));
    Result<Motion> m = ReadMotion(file);
    EXPECT_TRUE(m.ok()) << m.status().message();
    take = BuildTake(*m, TakeOptions{});
    take.performance.path = file;
    take.performance.content_hash = "0123456789abcdef";
    Result<std::unique_ptr<Catalog>> c = Catalog::Open(db, true);
    EXPECT_TRUE(c.ok()) << c.status().message();
    Result<std::int64_t> put = (*c)->Put(take);
    EXPECT_TRUE(put.ok()) << put.status().message();
    id = *put;
  }
  Result<std::string> Run(OutputFormat format, bool from_file = false) const {
    CurveOptions o;
    o.db_path = db;
    if (from_file)
      o.file = file;
    else
      o.performance = std::to_string(id);
    o.format = format;
    std::ostringstream out;
    Status st = RunCurve(o, out);
    if (!st.ok()) return st;
    return out.str();
  }
};

TEST(Curve, JsonHasOneValuePerFrameAndTheExtremaOfTheCatalog) {
  CurveArchive a;
  Result<std::string> out = a.Run(OutputFormat::kJson);
  ASSERT_TRUE(out.ok()) << out.status().message();
  const json j = json::parse(*out);
  EXPECT_EQ(j["source"], "catalog");
  EXPECT_EQ(j["performance"]["id"], a.id);
  EXPECT_EQ(j["performance"]["frames"], 300);
  const json& c = j["curve"];
  for (const char* col : {"frame", "time_s", "volume_l", "area_m2", "height_m",
                          "extremum", "keyframe", "keyframe_id"})
    ASSERT_EQ(c[col].size(), 300u) << col;
  int extrema = 0, selected = 0;
  for (int f = 0; f < 300; ++f) {
    EXPECT_EQ(c["frame"][f], f);
    EXPECT_NEAR(c["time_s"][f].get<double>(), f / 60.0, 5e-5);
    EXPECT_NEAR(c["volume_l"][f].get<double>(), a.take.curve.volume_l[f],
                5e-4 + 1e-6 * a.take.curve.volume_l[f]);
    EXPECT_NEAR(c["area_m2"][f].get<double>(), a.take.curve.area_m2[f], 5e-5);
    EXPECT_NEAR(c["height_m"][f].get<double>(), a.take.curve.height_m[f], 5e-5);
    // V = S_c * H_b (litres).
    EXPECT_NEAR(
        c["volume_l"][f].get<double>(),
        1000 * c["area_m2"][f].get<double>() * c["height_m"][f].get<double>(),
        0.1);
    if (!c["extremum"][f].is_null()) {
      ++extrema;
      EXPECT_TRUE(c["keyframe_id"][f].is_number());
    } else {
      EXPECT_FALSE(c["keyframe"][f].get<bool>());
      EXPECT_TRUE(c["keyframe_id"][f].is_null());
    }
    selected += c["keyframe"][f].get<bool>();
  }
  int want_selected = 0;
  for (const KeyframeRecord& k : a.take.keyframes) {
    want_selected += k.selected;
    EXPECT_EQ(c["extremum"][k.frame], std::string(ExtremumKindName(k.kind)));
    EXPECT_EQ(c["keyframe"][k.frame].get<bool>(), k.selected);
  }
  EXPECT_EQ(extrema, static_cast<int>(a.take.keyframes.size()));
  EXPECT_EQ(selected, want_selected);
  EXPECT_GT(want_selected, 2);
}

TEST(Curve, TheFileGivesWhatTheCatalogStores) {
  CurveArchive a;
  Result<std::string> cat = a.Run(OutputFormat::kCsv);
  Result<std::string> file = a.Run(OutputFormat::kCsv, /*from_file=*/true);
  ASSERT_TRUE(cat.ok()) << cat.status().message();
  ASSERT_TRUE(file.ok()) << file.status().message();
  // The same rows but for the key-frame ids, which only the catalog has.
  std::istringstream ci(*cat), fi(*file);
  std::string cl, fl;
  int lines = 0;
  while (std::getline(ci, cl) && std::getline(fi, fl)) {
    ++lines;
    EXPECT_EQ(cl.substr(0, cl.rfind(',')), fl.substr(0, fl.rfind(',')))
        << "line " << lines;
  }
  EXPECT_EQ(lines, 301);  // the header and one line per frame
  const json j =
      json::parse(a.Run(OutputFormat::kJson, /*from_file=*/true).value());
  EXPECT_EQ(j["source"], "file");
  EXPECT_TRUE(j["performance"]["id"].is_null());
}

TEST(Curve, TableListsEveryFrame) {
  CurveArchive a(120);
  Result<std::string> out = a.Run(OutputFormat::kTable);
  ASSERT_TRUE(out.ok()) << out.status().message();
  EXPECT_NE(out->find("performance " + std::to_string(a.id)),
            std::string::npos);
  EXPECT_NE(out->find("key-frame"), std::string::npos);
  int lines = 0;
  for (char ch : *out) lines += ch == '\n';
  EXPECT_EQ(lines, 3 + 2 + 120);  // facts, header and rule, frames
}

TEST(Curve, AGoneFileOrAnUnreadableTakeIsSaidPlainly) {
  CurveArchive a;
  std::filesystem::remove(a.file);
  CurveOptions o;
  o.file = a.file;
  std::ostringstream out;
  Status st = RunCurve(o, out);
  EXPECT_EQ(st.code(), Status::Code::kNotFound);
  EXPECT_NE(st.message().find("no such file"), std::string::npos)
      << st.message();
  // The catalog keeps the curve of a take whose file is gone...
  EXPECT_TRUE(a.Run(OutputFormat::kCsv).ok());
  // ... but not of one whose file no longer reads.
  {
    Result<std::unique_ptr<Catalog>> c = Catalog::Open(a.db, true);
    ASSERT_TRUE(c.ok());
    ASSERT_TRUE((*c)->MarkUnreadable(a.id, a.file + ":3:1: junk").ok());
  }
  Result<std::string> r = a.Run(OutputFormat::kJson);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), Status::Code::kNotFound);
  EXPECT_NE(r.status().message().find("no longer reads"), std::string::npos)
      << r.status().message();
}

}  // namespace
}  // namespace kinesphere
