// FindPhrase (src/search/find_phrase.cc) end to end on generated takes: a
// phrase of one take planted in another at a known time and tempo is found
// there; the query's own window is never a match; filters, copies and the
// errors a user can cause.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <map>
#include <sstream>
#include <string>

#include "kinesphere/catalog.h"
#include "kinesphere/ingest.h"
#include "kinesphere/phrase_search.h"
#include "synth/synth.h"
#include "test_support.h"

namespace kinesphere {
namespace {

namespace fs = std::filesystem;
using ::kinesphere::testing::TempDir;

std::string Dance(std::uint32_t seed, int frames, double fps = 60) {
  synth::SynthOptions o;
  o.dance = true;
  o.seed = seed;
  o.frames = frames;
  o.fps = fps;
  return synth::SynthesizeBvh(o);
}

// The source's phrase 8..12 s is danced in "planted.bvh" from 4 s, 1.5
// times slower (4..10 s of it), the rest of it at the source's tempo;
// other takes are other dances.
constexpr double kFrom = 8, kTo = 12, kAt = 4, kSlower = 1.5;

struct PhraseArchive {
  TempDir dir;
  std::string db;
  PhraseArchive() {
    fs::create_directory(dir.path() / "takes");
    const std::string source = Dance(1, 20 * 60);
    synth::RewriteOptions r;
    // Copy time -> source time: 0..4 shows 4..8, 4..10 shows 8..12 (1.5x
    // slower), 10..14 shows 12..16; turned and moved, at 50 fps.
    r.knots = {{0, 4}, {kAt, kFrom}, {kAt + 4 * kSlower, kTo}, {14, 16}};
    r.fps = 50;
    r.yaw_deg = 70;
    r.offset = {100, 0, -50};
    std::string error;
    const std::string planted = synth::RewriteBvh(source, r, &error);
    EXPECT_FALSE(planted.empty()) << error;
    Write("source.bvh", source);
    Write("planted.bvh", planted);
    std::string manifest = "path,group\nsource.bvh,a\nplanted.bvh,a\n";
    for (std::uint32_t seed = 2; seed < 8; ++seed) {
      const std::string name = "other" + std::to_string(seed) + ".bvh";
      Write(name, Dance(seed, 15 * 60, 30));
      manifest += name + ",b\n";
    }
    Write("kinesphere.csv", manifest);
    db = dir.file("a.db");
    IngestOptions io;
    io.db_path = db;
    io.paths = {dir.file("takes")};
    io.jobs = 1;
    Result<IngestReport> rep = Ingest(io);
    EXPECT_TRUE(rep.ok()) << rep.status().message();
  }
  void Write(const std::string& name, const std::string& bytes) {
    testing::WriteFile(dir.file("takes/" + name), bytes);
  }
  std::string path(const std::string& name) const {
    return dir.file("takes/" + name);
  }
  PhraseOptions Options() const {
    PhraseOptions o;
    o.db_path = db;
    o.performance = "source.bvh";
    o.from_s = kFrom;
    o.to_s = kTo;
    return o;
  }
};

PhraseArchive& Shared() {
  static PhraseArchive* a = new PhraseArchive();
  return *a;
}

TEST(FindPhrase, FindsThePlantedPhraseAtItsTimeAndTempo) {
  PhraseArchive& a = Shared();
  for (bool exact : {true, false}) {
    PhraseOptions o = a.Options();
    o.exact = exact;
    o.exact_scan_below = 0;  // the index, even here
    Result<PhraseAnswer> r = FindPhrase(o);
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_EQ(r->exact, exact);
    EXPECT_EQ(r->rows, 40);
    ASSERT_FALSE(r->results.empty());
    const PhraseMatch& best = r->results[0];
    EXPECT_EQ(best.path, a.path("planted.bvh")) << exact;
    EXPECT_NEAR(best.from_s, kAt, 0.35);
    EXPECT_NEAR(best.to_s, kAt + 4 * kSlower, 0.35);
    EXPECT_NEAR(best.tempo_ratio, kSlower, 0.12);
    // Not 0: a take's rows see 0.7 s either side, which is less of the
    // movement danced slower, and the centred half compares each side
    // minus its own mean.
    EXPECT_LT(best.score, 1.2);
    // Ranked, and the window never finds itself.
    for (std::size_t i = 0; i < r->results.size(); ++i) {
      const PhraseMatch& m = r->results[i];
      if (i > 0) EXPECT_LE(r->results[i - 1].score, m.score);
      if (m.path == a.path("source.bvh"))
        EXPECT_TRUE(m.to_s <= kFrom + 0.05 || m.from_s >= kTo - 0.05)
            << m.from_s << ".." << m.to_s;
      EXPECT_GE(m.tempo_ratio, 1 / 3.0 - 0.05);
      EXPECT_LE(m.tempo_ratio, 2.05);
    }
    if (r->results.size() > 1) EXPECT_GT(r->results[1].score, best.score);
  }
}

TEST(FindPhrase, AFileGivesWhatItsCatalogTakeGives) {
  PhraseArchive& a = Shared();
  PhraseOptions o = a.Options();
  Result<PhraseAnswer> by_perf = FindPhrase(o);
  o.performance.clear();
  o.file = a.path("source.bvh");
  Result<PhraseAnswer> by_file = FindPhrase(o);
  ASSERT_TRUE(by_perf.ok()) << by_perf.status().message();
  ASSERT_TRUE(by_file.ok()) << by_file.status().message();
  EXPECT_EQ(by_file->self, by_perf->self);
  ASSERT_EQ(by_file->results.size(), by_perf->results.size());
  for (std::size_t i = 0; i < by_file->results.size(); ++i) {
    EXPECT_EQ(by_file->results[i].performance_id,
              by_perf->results[i].performance_id);
    // The catalog's rows are stored within 5e-3 per value (9-bit bone
    // directions, track_codec.h); the file's are exact.
    EXPECT_NEAR(by_file->results[i].score, by_perf->results[i].score, 5e-3);
  }
}

TEST(FindPhrase, ExcludeSelfAndFiltersLeaveTakesOut) {
  PhraseArchive& a = Shared();
  PhraseOptions o = a.Options();
  o.exclude_self = true;
  o.n = 50;
  Result<PhraseAnswer> r = FindPhrase(o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_FALSE(r->results.empty());
  for (const PhraseMatch& m : r->results)
    EXPECT_NE(m.path, a.path("source.bvh"));
  // A path filter that keeps only the other dances: the planted take is
  // not among the answers.
  Result<MetadataFilter> f = MakeFilter({"group=b"}, {});
  ASSERT_TRUE(f.ok()) << f.status().message();
  o.filter = *f;
  r = FindPhrase(o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->filter_performances, 6);
  for (const PhraseMatch& m : r->results)
    EXPECT_NE(m.path.find("other"), std::string::npos) << m.path;
  o.n = 2;
  r = FindPhrase(o);
  ASSERT_TRUE(r.ok());
  EXPECT_LE(r->results.size(), 2u);
}

TEST(FindPhrase, ErrorsSayWhatIsWrong) {
  PhraseArchive& a = Shared();
  const auto error = [&](PhraseOptions o) {
    Result<PhraseAnswer> r = FindPhrase(o);
    EXPECT_FALSE(r.ok());
    return r.ok() ? std::string() : r.status().message();
  };
  PhraseOptions o = a.Options();
  o.from_s = 12;
  o.to_s = 8;
  EXPECT_NE(error(o).find("must be before --to"), std::string::npos);
  o.from_s = 18;
  o.to_s = 22;  // the take lasts 20 s
  EXPECT_NE(error(o).find("is outside"), std::string::npos);
  o.from_s = 5;
  o.to_s = 5.5;
  EXPECT_NE(error(o).find("1 s to 30 s long"), std::string::npos);
  o.to_s = 40;
  o.from_s = 2;
  EXPECT_NE(error(o).find("is outside"), std::string::npos);
  o = a.Options();
  o.from_s.reset();
  EXPECT_NE(error(o).find("--from S --to E"), std::string::npos);
  o = a.Options();
  o.file = a.path("source.bvh");
  EXPECT_NE(error(o).find("exactly one query"), std::string::npos);
  o = a.Options();
  o.performance = "no-such-take";
  EXPECT_FALSE(error(o).empty());
  o = a.Options();
  o.n = 0;
  EXPECT_NE(error(o).find("-n must be"), std::string::npos);
}

// A catalog take indexed before the rows were stored (its take_motion row
// gone, as in a catalog from before schema 9): the query says to re-index.
TEST(FindPhrase, ATakeWithoutRowsSaysReindex) {
  TempDir dir;
  const std::string db = dir.file("old.db");
  fs::copy_file(Shared().db, db);
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &raw), SQLITE_OK);
  EXPECT_EQ(
      sqlite3_exec(raw, "DELETE FROM take_motion", nullptr, nullptr, nullptr),
      SQLITE_OK);
  sqlite3_close(raw);
  PhraseOptions o = Shared().Options();
  o.db_path = db;
  Result<PhraseAnswer> r = FindPhrase(o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), Status::Code::kNotFound);
  EXPECT_NE(r.status().message().find("re-index"), std::string::npos)
      << r.status().message();
  // From a file, the query has rows; the archive has none.
  o.performance.clear();
  o.file = Shared().path("source.bvh");
  r = FindPhrase(o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("re-run kinesphere-index"),
            std::string::npos)
      << r.status().message();
}

}  // namespace
}  // namespace kinesphere

namespace kinesphere {
namespace {

// A damaged index file (a byte of every KiB of its rows flipped, the
// header and block table intact, so that it maps and fails only when a
// search reads it) is rebuilt by the query that finds it, which answers as
// from a sound one.
TEST(FindPhrase, ADamagedIndexFileIsRebuiltAndTheAnswerStands) {
  PhraseArchive& a = Shared();
  TempDir dir;
  const std::string db = dir.file("copy.db");
  fs::copy_file(a.db, db);
  PhraseOptions o = a.Options();
  o.db_path = db;
  o.exact_scan_below = 0;
  std::ostringstream notes;
  o.notes = &notes;
  Result<PhraseAnswer> sound = FindPhrase(o);
  ASSERT_TRUE(sound.ok()) << sound.status().message();
  const std::string idx = db + ".phrase-rows.idx";
  ASSERT_TRUE(fs::exists(idx)) << notes.str();
  std::string bytes = testing::ReadFile(idx);
  const std::size_t rows = static_cast<std::size_t>(sound->searched_rows);
  for (std::size_t at = 4096; at < 4096 + rows * (8 + 612); at += 1024)
    bytes[at] = static_cast<char>(bytes[at] ^ 0x5a);
  testing::WriteFile(idx, bytes);
  notes.str("");
  Result<PhraseAnswer> again = FindPhrase(o);
  ASSERT_TRUE(again.ok()) << again.status().message();
  EXPECT_NE(notes.str().find("rebuilding"), std::string::npos) << notes.str();
  ASSERT_EQ(again->results.size(), sound->results.size());
  EXPECT_EQ(again->results[0].performance_id,
            sound->results[0].performance_id);
  EXPECT_NE(testing::ReadFile(idx), bytes);  // saved over the bad file
}

}  // namespace
}  // namespace kinesphere
