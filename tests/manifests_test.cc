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

Manifest Make(const std::string& text, const std::string& path = kSource) {
  Manifest m = ParseManifest(text, path, fs::path(path).parent_path());
  m.path = path;
  return m;
}

const auto kNothingVanished = [](const std::string&) { return false; };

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
                                      Takes(), {}, kNothingVanished);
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
      Takes(), {}, kNothingVanished);
  ASSERT_EQ(p.warnings.size(), 2u);
  EXPECT_NE(p.warnings[0].find(kSource + ":3: 'noh/missing.bvh' matches no "
                                         "take"),
            std::string::npos)
      << p.warnings[0];
  EXPECT_NE(p.warnings[1].find(":4: 'ballet/*'"), std::string::npos);
  EXPECT_EQ(p.changes.size(), 1u);
}

TEST(PlanMetadata, UnchangedManifestChangesNothingAndARemovedRowDrops) {
  const Manifest m = Make("path,style,piece\nnoh/a.bvh,Noh,Hagoromo\n");
  MetadataPlan first = PlanMetadata({m}, Takes(), {}, kNothingVanished);
  ASSERT_EQ(first.changes.size(), 1u);
  const MetadataEntries stored = first.changes;
  EXPECT_TRUE(
      PlanMetadata({m}, Takes(), stored, kNothingVanished).changes.empty());
  // The piece cell emptied: the piece goes, the style stays.
  MetadataPlan edited =
      PlanMetadata({Make("path,style,piece\nnoh/a.bvh,Noh,\n")}, Takes(),
                   stored, kNothingVanished);
  ASSERT_EQ(edited.changes.size(), 1u);
  EXPECT_EQ(edited.changes.at(1).count("piece"), 0u);
  EXPECT_EQ(edited.changes.at(1).at("style").value, "Noh");
  // The row deleted: all of it goes.
  MetadataPlan removed =
      PlanMetadata({Make("path,style\n")}, Takes(), stored, kNothingVanished);
  ASSERT_EQ(removed.changes.size(), 1u);
  EXPECT_TRUE(removed.changes.at(1).empty());
}

TEST(PlanMetadata, AMovedTakeKeepsItsMetadataUntilARowNamesIt) {
  const Manifest m = Make("path,style\nnoh/a.bvh,Noh\n");
  const MetadataEntries stored =
      PlanMetadata({m}, Takes(), {}, kNothingVanished).changes;
  // Performance 1 now lives at another path (a move kept its id).
  auto takes = Takes();
  takes[0].second = "/archive/noh/renamed.bvh";
  MetadataPlan p = PlanMetadata({m}, takes, stored, kNothingVanished);
  EXPECT_TRUE(p.changes.empty());    // kept as it was
  ASSERT_EQ(p.warnings.size(), 1u);  // and the stale row is named
  EXPECT_NE(p.warnings[0].find(":2: 'noh/a.bvh'"), std::string::npos);
  // Once the manifest names the new path, its row applies.
  p = PlanMetadata({Make("path,style\nnoh/renamed.bvh,Folk\n")}, takes, stored,
                   kNothingVanished);
  ASSERT_EQ(p.changes.size(), 1u);
  EXPECT_EQ(p.changes.at(1).at("style").value, "Folk");
  EXPECT_EQ(p.changes.at(1).at("style").applied_path,
            "/archive/noh/renamed.bvh");
}

TEST(PlanMetadata, OtherManifestsAreKeptAndAVanishedOneDrops) {
  const Manifest other =
      Make("path,piece\n/archive/noh/a.bvh,Hagoromo\n", "/notes/extra.csv");
  const MetadataEntries stored =
      PlanMetadata({other}, Takes(), {}, kNothingVanished).changes;
  // A run that reads only the archive's own manifest keeps extra.csv's.
  MetadataPlan p = PlanMetadata({Make("path,style\nnoh/a.bvh,Noh\n")}, Takes(),
                                stored, kNothingVanished);
  ASSERT_EQ(p.changes.size(), 1u);
  EXPECT_EQ(p.changes.at(1).at("piece").value, "Hagoromo");
  EXPECT_EQ(p.changes.at(1).at("style").value, "Noh");
  // ... and where both give a key, the manifest given by hand keeps it.
  p = PlanMetadata({Make("path,piece\nnoh/a.bvh,Other\n")}, Takes(), stored,
                   kNothingVanished);
  EXPECT_TRUE(p.changes.empty());
  // A manifest that is gone from a folder being indexed takes its values.
  p = PlanMetadata({}, Takes(), stored, [](const std::string& source) {
    return source == "/notes/extra.csv";
  });
  ASSERT_EQ(p.changes.size(), 1u);
  EXPECT_TRUE(p.changes.at(1).empty());
}

TEST(PlanMetadata, ATakeNotYetInTheCatalogIsCountedNotChanged) {
  const MetadataPlan p =
      PlanMetadata({Make("path,style\nnew.bvh,Noh\n")},
                   {{0, "/archive/new.bvh"}}, {}, kNothingVanished);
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
