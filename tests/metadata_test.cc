// Metadata manifests and filters (src/metadata/metadata.cc).
#include "kinesphere/metadata.h"

#include <gtest/gtest.h>

#include <string>
#include <tuple>
#include <vector>

#include "test_support.h"
#include "util/text_search.h"

namespace kinesphere {
namespace {

using ::kinesphere::testing::TempDir;
using ::kinesphere::testing::WriteFile;

Manifest Parse(const std::string& text) {
  return ParseManifest(text, "m.csv", "/archive");
}

std::string AllWarnings(const Manifest& m) {
  std::string s;
  for (const std::string& w : m.warnings) s += w + "\n";
  return s;
}

TEST(ParseManifest, ReadsQuotedFieldsCrlfAndABom) {
  const Manifest m = Parse(
      "\xef\xbb\xbfpath,Performer ,Piece,tags,notes\r\n"
      "noh/a.bvh,Kanze Hisao,Hagoromo,\" solo ; mask;;Solo\",\"one, two\r\n"
      "and \"\"three\"\"\"\r\n"
      "\r\n"
      "./noh\\b.bvh,  Sato  ,,,\r\n");
  EXPECT_TRUE(m.warnings.empty()) << AllWarnings(m);
  ASSERT_EQ(m.columns, (std::vector<std::string>{"path", "performer", "piece",
                                                 "tags", "notes"}));
  ASSERT_EQ(m.rows.size(), 2u);
  EXPECT_EQ(m.rows[0].line, 2);
  EXPECT_EQ(m.rows[0].pattern, "noh/a.bvh");
  EXPECT_EQ(m.rows[0].values.at("performer"), "Kanze Hisao");
  EXPECT_EQ(m.rows[0].values.at("tags"), "solo;mask");
  EXPECT_EQ(m.rows[0].values.at("notes"), "one, two\r\nand \"three\"");
  // The quoted field ran over a line: the next row starts on line 5.
  EXPECT_EQ(m.rows[1].line, 5);
  EXPECT_EQ(m.rows[1].pattern, "noh/b.bvh");
  EXPECT_EQ(m.rows[1].values.at("performer"), "Sato");
  EXPECT_EQ(m.rows[1].values.count("piece"), 0u);  // empty cells are absent
}

TEST(ParseManifest, BadLinesAreWarningsNamingTheLineAndTheRestIsUsed) {
  const Manifest m = Parse(
      "path,performer,style\n"
      "a.bvh,A,Noh\n"
      "\"b.bvh,B\n"  // never closed
      "c.bvh,C,Folk,extra\n"
      ",D,Noh\n"
      "e.bvh,caf\xe9,Noh\n"  // Latin-1
      "a.bvh,A2,\n"
      "f.bvh,F,Noh");  // no final newline
  const std::string w = AllWarnings(m);
  EXPECT_NE(w.find("m.csv:3: a quoted field is never closed"),
            std::string::npos)
      << w;
  EXPECT_NE(w.find("m.csv:4: 4 fields where the header has 3"),
            std::string::npos)
      << w;
  EXPECT_NE(w.find("m.csv:5: no path"), std::string::npos) << w;
  EXPECT_NE(w.find("m.csv:6: not UTF-8 (byte 0xe9 in column 2"),
            std::string::npos)
      << w;
  EXPECT_NE(w.find("m.csv:7: repeats the path 'a.bvh' of line 2"),
            std::string::npos)
      << w;
  EXPECT_EQ(m.warnings.size(), 5u) << w;
  std::vector<std::string> patterns;
  for (const ManifestRow& r : m.rows) patterns.push_back(r.pattern);
  EXPECT_EQ(patterns,
            (std::vector<std::string>{"a.bvh", "c.bvh", "a.bvh", "f.bvh"}));
  EXPECT_EQ(m.rows[1].values.at("style"), "Folk");
  EXPECT_EQ(m.rows[3].line, 8);
}

TEST(ParseManifest, Utf16OrNoPathColumnIgnoresTheManifest) {
  Manifest m = Parse(std::string("\xff\xfep\0a\0t\0h\0", 10));
  ASSERT_EQ(m.warnings.size(), 1u);
  EXPECT_NE(m.warnings[0].find("UTF-16"), std::string::npos);
  EXPECT_TRUE(m.rows.empty());
  m = Parse("file,performer\na.bvh,A\n");
  ASSERT_EQ(m.warnings.size(), 1u);
  EXPECT_NE(m.warnings[0].find("m.csv:1: the header has no 'path' column"),
            std::string::npos);
  EXPECT_TRUE(m.rows.empty());
  m = Parse("");
  ASSERT_EQ(m.warnings.size(), 1u);
  EXPECT_NE(m.warnings[0].find("empty"), std::string::npos);
}

TEST(ParseManifest, RepeatedColumnKeepsTheFirst) {
  const Manifest m = Parse("path,style,Style\na.bvh,Noh,Folk\n");
  ASSERT_EQ(m.rows.size(), 1u);
  EXPECT_EQ(m.rows[0].values.at("style"), "Noh");
  ASSERT_EQ(m.warnings.size(), 1u);
  EXPECT_NE(m.warnings[0].find("column 'style' appears twice"),
            std::string::npos);
}

TEST(ReadManifest, ResolvesTheFolderAndNamesAnUnreadableFile) {
  TempDir dir;
  const std::string path = dir.file("kinesphere.csv");
  WriteFile(path, "path,style\na.bvh,Noh\n");
  Result<Manifest> m = ReadManifest(path);
  ASSERT_TRUE(m.ok()) << m.status().message();
  EXPECT_EQ(m->folder, std::filesystem::canonical(dir.path()).string());
  EXPECT_EQ(m->path, std::filesystem::canonical(path).string());
  Result<Manifest> missing = ReadManifest(dir.file("nope.csv"));
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("nope.csv"), std::string::npos);
}

TEST(GlobMatch, StarStaysInAFolderAndDoubleStarCrossesThem) {
  EXPECT_TRUE(GlobMatch("noh/*.bvh", "noh/a.bvh"));
  EXPECT_FALSE(GlobMatch("noh/*.bvh", "noh/deep/a.bvh"));
  EXPECT_FALSE(GlobMatch("noh/*.bvh", "noh/a.c3d"));
  EXPECT_TRUE(GlobMatch("noh/**/*.bvh", "noh/deep/er/a.bvh"));
  EXPECT_TRUE(GlobMatch("noh/**/*.bvh", "noh/a.bvh"));
  EXPECT_TRUE(GlobMatch("**", "x/y/z.c3d"));
  EXPECT_TRUE(GlobMatch("take_?.bvh", "take_1.bvh"));
  EXPECT_FALSE(GlobMatch("take_?.bvh", "take_12.bvh"));
  EXPECT_TRUE(GlobMatch("take_[0-4].bvh", "take_3.bvh"));
  EXPECT_FALSE(GlobMatch("take_[!0-4].bvh", "take_3.bvh"));
  EXPECT_TRUE(GlobMatch("/abs/*/x.bvh", "/abs/noh/x.bvh"));
  // Without glob characters: the file itself, or a folder's takes.
  EXPECT_TRUE(GlobMatch("noh/a.bvh", "noh/a.bvh"));
  EXPECT_TRUE(GlobMatch("noh", "noh/deep/a.bvh"));
  EXPECT_TRUE(GlobMatch("noh/", "noh/a.bvh"));
  EXPECT_FALSE(GlobMatch("noh", "nohx/a.bvh"));
  EXPECT_FALSE(GlobMatch("noh/a.bvh", "noh/a.bvh.bak"));
}

TEST(MetadataFilter, WhereIgnoresCaseSubstringAndTagsMustAllBeThere) {
  const Metadata m = {
      {"performer", "Kanze Hisao"}, {"style", "Noh"}, {"tags", "solo;Mask"}};
  auto filter = [](std::vector<std::string> where,
                   std::vector<std::string> tags) {
    Result<MetadataFilter> f = MakeFilter(where, tags);
    EXPECT_TRUE(f.ok()) << f.status().message();
    return *f;
  };
  const std::string path = "/archive/noh/a.bvh";
  EXPECT_TRUE(filter({}, {}).Matches(m, path, "bvh"));
  EXPECT_TRUE(filter({"style=noh"}, {}).Matches(m, path, "bvh"));
  EXPECT_FALSE(filter({"style=no"}, {}).Matches(m, path, "bvh"));
  EXPECT_TRUE(filter({"Performer~hisao"}, {}).Matches(m, path, "bvh"));
  EXPECT_TRUE(
      filter({"style=Noh", "performer~kanze"}, {}).Matches(m, path, "bvh"));
  EXPECT_FALSE(
      filter({"style=Noh", "performer~sato"}, {}).Matches(m, path, "bvh"));
  EXPECT_FALSE(filter({"piece~x"}, {}).Matches(m, path, "bvh"));  // absent
  EXPECT_TRUE(filter({}, {"mask"}).Matches(m, path, "bvh"));
  EXPECT_TRUE(filter({}, {"MASK", "solo"}).Matches(m, path, "bvh"));
  EXPECT_FALSE(filter({}, {"mask", "group"}).Matches(m, path, "bvh"));
  EXPECT_FALSE(filter({}, {"mas"}).Matches(m, path, "bvh"));
  EXPECT_TRUE(filter({"tags=solo"}, {}).Matches(m, path, "bvh"));
  EXPECT_TRUE(filter({"path~/noh/"}, {}).Matches(m, path, "bvh"));
  EXPECT_TRUE(filter({"format=BVH"}, {}).Matches(m, path, "bvh"));
  EXPECT_FALSE(filter({"format=c3d"}, {}).Matches(m, path, "bvh"));
  EXPECT_EQ(filter({"style=Noh", "performer~kanze"}, {"solo"}).Describe(),
            "style=Noh, performer~kanze, tag solo");
}

// Regression (issue 24, 4): KEY~TEXT was a naive scan, len(value) *
// len(TEXT) character comparisons: a long value of one repeated character
// and a TEXT of that character plus another (32 such terms fit in one
// server URL). The search is Knuth-Morris-Pratt now, counted here.
TEST(MetadataFilter, SubstringTermsCostTimeLinearInTheirLengths) {
  const std::string value(200000, 'a');
  const std::string text = std::string(2000, 'a') + "b";
  std::size_t steps = 0;
  EXPECT_FALSE(internal::ContainsIgnoreCase(value, text, &steps));
  EXPECT_LE(steps, 2 * (value.size() + text.size()));  // naive: 4e8
  EXPECT_TRUE(internal::ContainsIgnoreCase(value + "AB", text, &steps));
  EXPECT_LE(steps, 2 * (value.size() + 2 + text.size()));
  // And through the filter: the same answers as before.
  Result<MetadataFilter> f = MakeFilter({"notes~" + text}, {});
  ASSERT_TRUE(f.ok());
  EXPECT_FALSE(f->Matches({{"notes", value}}, "/a.bvh", "bvh"));
  EXPECT_TRUE(f->Matches({{"notes", "x" + value + "aB"}}, "/a.bvh", "bvh"));
  for (const auto& [hay, needle, want] :
       std::vector<std::tuple<std::string, std::string, bool>>{
           {"abcabcabd", "abcabd", true},
           {"ABCABCABD", "cabd", true},
           {"aabaabaaa", "aabaaa", true},
           {"aabaabaab", "aabaaa", false},
           {"", "", true},
           {"abc", "", true},
           {"ab", "abc", false},
           {"Kanze Hisao", "HISAO", true}})
    EXPECT_EQ(internal::ContainsIgnoreCase(hay, needle), want)
        << hay << " / " << needle;
}

TEST(MetadataFilter, ABadWhereSaysWhatToWrite) {
  for (const char* bad : {"style", "=Noh", "style=", "  ~  "}) {
    Result<MetadataFilter> f = MakeFilter({bad}, {});
    ASSERT_FALSE(f.ok()) << bad;
    EXPECT_NE(f.status().message().find("KEY=VALUE"), std::string::npos);
  }
  EXPECT_FALSE(MakeFilter({}, {" "}).ok());
}

TEST(NormalKey, LowersTrimsAndJoinsWords) {
  EXPECT_EQ(NormalKey("  Date of  Birth "), "date_of_birth");
  EXPECT_EQ(NormalKey("PATH"), "path");
  EXPECT_EQ(
      OrderMetadataKeys({"zeta", "tags", "alpha", "performer", "date"}),
      (std::vector<std::string>{"performer", "date", "tags", "alpha", "zeta"}));
}

}  // namespace
}  // namespace kinesphere
