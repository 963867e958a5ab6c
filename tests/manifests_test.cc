// Applying manifests to performances (src/ingest/manifests.cc).
#include "ingest/manifests.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "test_support.h"

namespace kinesphere::internal {
namespace {

namespace fs = std::filesystem;
using ::kinesphere::testing::TempDir;
using ::kinesphere::testing::WriteFile;

const std::string kSource = "/archive/kinesphere.csv";

// A manifest read this run; `given` as ManifestSource::given.
ManifestSource Make(const std::string& text, const std::string& path = kSource,
                    std::int64_t given = 0) {
  ManifestSource src;
  src.path = path;
  src.given = given;
  src.present = true;
  src.manifest = ParseManifest(text, path, fs::path(path).parent_path());
  src.manifest.path = path;
  return src;
}

// A remembered manifest that is gone.
ManifestSource Gone(const std::string& path, std::int64_t given = 0) {
  ManifestSource src;
  src.path = path;
  src.given = given;
  return src;
}

std::vector<std::pair<std::int64_t, std::string>> Takes() {
  return {{1, "/archive/noh/a.bvh"},
          {2, "/archive/noh/b.bvh"},
          {3, "/archive/noh/deep/c.bvh"},
          {4, "/archive/folk/d.c3d"},
          {5, "/elsewhere/e.bvh"}};
}

std::string Value(const MetadataPlan& p, std::int64_t id,
                  const std::string& key) {
  auto it = p.changes.find(id);
  if (it == p.changes.end()) return "<unchanged>";
  auto k = it->second.find(key);
  return k == it->second.end() ? "" : k->second.value;
}

TEST(PlanMetadata, GlobsFoldersAndLaterRowsOverride) {
  const MetadataPlan p = PlanMetadata({Make("path,style,performer\n"
                                            "noh/*.bvh,Noh,Ensemble\n"
                                            "noh/a.bvh,,Kanze\n"
                                            "folk,Folk,\n"
                                            "/elsewhere/e.bvh,Ballet,\n"
                                            "noh/**/*.bvh,,Deep\n")},
                                      Takes(), {});
  EXPECT_TRUE(p.warnings.empty());
  EXPECT_EQ(Value(p, 1, "style"), "Noh");
  EXPECT_EQ(Value(p, 1, "performer"), "Deep");  // line 6 is later
  EXPECT_EQ(Value(p, 2, "performer"), "Deep");
  EXPECT_EQ(Value(p, 3, "style"), "");  // noh/*.bvh is one folder deep
  EXPECT_EQ(Value(p, 3, "performer"), "Deep");
  EXPECT_EQ(Value(p, 4, "style"), "Folk");
  EXPECT_EQ(Value(p, 5, "style"), "Ballet");
  EXPECT_EQ(p.takes_with_metadata, 5);
  const MetadataEntry& e = p.changes.at(1).at("style");
  EXPECT_EQ(e.source, kSource);
  EXPECT_EQ(e.source_line, 2);
  EXPECT_EQ(e.applied_path, "/archive/noh/a.bvh");
}

TEST(PlanMetadata, ARowMatchingNothingIsAWarningNamingItsLine) {
  const MetadataPlan p = PlanMetadata(
      {Make("path,style\nnoh/a.bvh,Noh\nnoh/missing.bvh,Noh\nballet/*,X\n")},
      Takes(), {});
  ASSERT_EQ(p.warnings.size(), 2u);
  EXPECT_NE(p.warnings[0].find(kSource + ":3: 'noh/missing.bvh' matches no "
                                         "take"),
            std::string::npos)
      << p.warnings[0];
  EXPECT_NE(p.warnings[1].find(":4: 'ballet/*'"), std::string::npos);
  EXPECT_EQ(p.changes.size(), 1u);
}

TEST(PlanMetadata, UnchangedManifestChangesNothingAndARemovedRowDrops) {
  const ManifestSource m = Make("path,style,piece\nnoh/a.bvh,Noh,Hagoromo\n");
  MetadataPlan first = PlanMetadata({m}, Takes(), {});
  ASSERT_EQ(first.changes.size(), 1u);
  const MetadataEntries stored = first.changes;
  EXPECT_TRUE(PlanMetadata({m}, Takes(), stored).changes.empty());
  // The piece cell emptied: the piece goes, the style stays.
  MetadataPlan edited = PlanMetadata(
      {Make("path,style,piece\nnoh/a.bvh,Noh,\n")}, Takes(), stored);
  ASSERT_EQ(edited.changes.size(), 1u);
  EXPECT_EQ(edited.changes.at(1).count("piece"), 0u);
  EXPECT_EQ(edited.changes.at(1).at("style").value, "Noh");
  // The row deleted: all of it goes.
  MetadataPlan removed = PlanMetadata({Make("path,style\n")}, Takes(), stored);
  ASSERT_EQ(removed.changes.size(), 1u);
  EXPECT_TRUE(removed.changes.at(1).empty());
}

TEST(PlanMetadata, AMovedTakeKeepsItsMetadataUntilARowNamesIt) {
  const ManifestSource m = Make("path,style\nnoh/a.bvh,Noh\n");
  const MetadataEntries stored = PlanMetadata({m}, Takes(), {}).changes;
  // Performance 1 now lives at another path (a move kept its id).
  auto takes = Takes();
  takes[0].second = "/archive/noh/renamed.bvh";
  MetadataPlan p = PlanMetadata({m}, takes, stored);
  EXPECT_TRUE(p.changes.empty());    // kept as it was
  ASSERT_EQ(p.warnings.size(), 1u);  // and the stale row is named
  EXPECT_NE(p.warnings[0].find(":2: 'noh/a.bvh'"), std::string::npos);
  // Once the manifest names the new path, its row applies.
  p = PlanMetadata({Make("path,style\nnoh/renamed.bvh,Folk\n")}, takes, stored);
  ASSERT_EQ(p.changes.size(), 1u);
  EXPECT_EQ(p.changes.at(1).at("style").value, "Folk");
  EXPECT_EQ(p.changes.at(1).at("style").applied_path,
            "/archive/noh/renamed.bvh");
}

// Regression (issue 19.3): a newer --metadata file never overrode an older
// one ("sticky"). The one given more recently wins, over the folders' too;
// each value not applied is named once with why; a manifest that is gone
// keeps its values (and says so) until forgotten.
TEST(PlanMetadata, RegressionTheManifestGivenLastWinsAndAGoneOneIsKept) {
  const ManifestSource folder = Make("path,style\nnoh/a.bvh,Noh\n");
  const ManifestSource n1 = Make(
      "path,performer\n/archive/noh/a.bvh,First Name\n", "/notes/n1.csv", 1);
  const ManifestSource n2 =
      Make("path,performer,style\n/archive/noh/a.bvh,Second Name,Kabuki\n",
           "/notes/n2.csv", 2);
  const MetadataEntries stored =
      PlanMetadata({folder, n1}, Takes(), {}).changes;
  EXPECT_EQ(stored.at(1).at("performer").value, "First Name");
  MetadataPlan p = PlanMetadata({folder, n1, n2}, Takes(), stored);
  ASSERT_EQ(p.changes.size(), 1u);
  EXPECT_EQ(p.changes.at(1).at("performer").value, "Second Name");
  EXPECT_EQ(p.changes.at(1).at("performer").source, "/notes/n2.csv");
  EXPECT_EQ(p.changes.at(1).at("style").value, "Kabuki");
  ASSERT_EQ(p.overridden.size(), 2u);
  EXPECT_EQ(p.overridden[0],
            "/archive/kinesphere.csv:2: style 'Noh' is not applied to "
            "/archive/noh/a.bvh: /notes/n2.csv:2 gives 'Kabuki' (a "
            "--metadata file wins over the folders' kinesphere.csv)");
  EXPECT_EQ(p.overridden[1],
            "/notes/n1.csv:2: performer 'First Name' is not applied to "
            "/archive/noh/a.bvh: /notes/n2.csv:2 gives 'Second Name' (given "
            "with --metadata more recently)");
  const MetadataEntries now = p.changes;
  // n2 deleted: its values are kept, and counted as such.
  p = PlanMetadata({folder, n1, Gone("/notes/n2.csv", 2)}, Takes(), now);
  EXPECT_TRUE(p.changes.empty());
  EXPECT_EQ(p.kept_from_gone.at("/notes/n2.csv"), 2);
  // n2 forgotten: the others' values come back.
  p = PlanMetadata({folder, n1}, Takes(), now);
  ASSERT_EQ(p.changes.size(), 1u);
  EXPECT_EQ(p.changes.at(1).at("performer").value, "First Name");
  EXPECT_EQ(p.changes.at(1).at("style").value, "Noh");
  EXPECT_TRUE(p.kept_from_gone.empty());
  // A manifest not among the sources at all gives nothing.
  p = PlanMetadata({}, Takes(), now);
  ASSERT_EQ(p.changes.size(), 1u);
  EXPECT_TRUE(p.changes.at(1).empty());
}

TEST(PlanMetadata, SortByPrecedenceFoldersByDepthThenGivenByRecency) {
  std::vector<ManifestSource> s = {
      Gone("/n/late.csv", 7), Gone("/a/b/kinesphere.csv"),
      Gone("/n/early.csv", 3), Gone("/a/kinesphere.csv")};
  SortByPrecedence(&s);
  std::vector<std::string> order;
  for (const ManifestSource& m : s) order.push_back(m.path);
  EXPECT_EQ(order, (std::vector<std::string>{"/a/kinesphere.csv",
                                             "/a/b/kinesphere.csv",
                                             "/n/early.csv", "/n/late.csv"}));
}

TEST(PlanMetadata, ATakeNotYetInTheCatalogIsCountedNotChanged) {
  const MetadataPlan p = PlanMetadata({Make("path,style\nnew.bvh,Noh\n")},
                                      {{0, "/archive/new.bvh"}}, {});
  EXPECT_TRUE(p.changes.empty());
  EXPECT_EQ(p.takes_with_metadata, 1);
  EXPECT_TRUE(p.warnings.empty());
}

TEST(FindManifests, FoldersAboveThenWalkedThenGivenLast) {
  TempDir dir;
  const fs::path root = fs::canonical(dir.path());
  fs::create_directories(root / "archive" / "noh");
  WriteFile((root / "kinesphere.csv").string(), "path\n");
  WriteFile((root / "archive" / "noh" / "kinesphere.csv").string(), "path\n");
  WriteFile((root / "archive" / "kinesphere.csv").string(), "path\n");
  WriteFile((root / "extra.csv").string(), "path\n");
  const std::vector<std::string> found =
      FindManifests({(root / "archive").string()},
                    {(root / "archive" / "noh" / "kinesphere.csv").string(),
                     (root / "archive" / "kinesphere.csv").string()},
                    {(root / "extra.csv").string()});
  EXPECT_EQ(found, (std::vector<std::string>{
                       (root / "kinesphere.csv").string(),
                       (root / "archive" / "kinesphere.csv").string(),
                       (root / "archive" / "noh" / "kinesphere.csv").string(),
                       (root / "extra.csv").string()}));
  // A file PATH finds its own folder's manifest.
  const std::vector<std::string> for_file =
      FindManifests({(root / "archive" / "noh" / "x.bvh").string()}, {}, {});
  ASSERT_FALSE(for_file.empty());
  EXPECT_EQ(for_file.back(),
            (root / "archive" / "noh" / "kinesphere.csv").string());
}

}  // namespace
}  // namespace kinesphere::internal
