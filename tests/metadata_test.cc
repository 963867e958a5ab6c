// Metadata manifests and filters (src/metadata/metadata.cc).
#include "kinesphere/metadata.h"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <new>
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

// Runs `work` in a child process whose CPU time is capped at `cpu_s`
// seconds and whose address space may grow by at most `mb` MiB: a guard
// against work quadratic or exponential in its input, or memory many times
// it, with a margin of a thousand or more over what the bounded code needs
// (which bench/README.md measures); it is not a timing. The child exits 0
// when `work` returns true.
::testing::AssertionResult Bounded(const std::function<bool()>& work, int cpu_s,
                                   int mb) {
  std::fflush(nullptr);
  const pid_t child = ::fork();
  if (child < 0) return ::testing::AssertionFailure() << "fork failed";
  if (child == 0) {
    std::uint64_t vm_kb = 0;
    const std::string status =
        ::kinesphere::testing::ReadFile("/proc/self/status");
    const std::size_t at = status.find("VmSize:");
    if (at != std::string::npos) vm_kb = std::stoull(status.substr(at + 7));
    rlimit as;
    as.rlim_cur = as.rlim_max =
        (vm_kb << 10) + (static_cast<std::uint64_t>(mb) << 20);
    rlimit cpu;
    cpu.rlim_cur = cpu_s;
    cpu.rlim_max = cpu_s + 1;
    if (vm_kb == 0 || ::setrlimit(RLIMIT_AS, &as) != 0 ||
        ::setrlimit(RLIMIT_CPU, &cpu) != 0)
      ::_exit(4);
    bool ok = false;
    try {
      ok = work();
    } catch (const std::bad_alloc&) {
      ::_exit(5);
    }
    ::_exit(ok ? 0 : 6);
  }
  int ws = 0;
  if (::waitpid(child, &ws, 0) != child)
    return ::testing::AssertionFailure() << "waitpid failed";
  if (WIFSIGNALED(ws) && WTERMSIG(ws) == SIGXCPU)
    return ::testing::AssertionFailure()
           << "used more than " << cpu_s << " s of CPU (quadratic?)";
  if (WIFSIGNALED(ws))
    return ::testing::AssertionFailure() << "died of signal " << WTERMSIG(ws);
  if (WEXITSTATUS(ws) == 5)
    return ::testing::AssertionFailure()
           << "needed more than " << mb << " MiB of memory";
  if (WEXITSTATUS(ws) != 0)
    return ::testing::AssertionFailure()
           << "the work's result was wrong (exit " << WEXITSTATUS(ws) << ")";
  return ::testing::AssertionSuccess();
}

// Issue 19, point 13: a manifest line of megabytes of commas made every
// empty field a string before the field count was checked (32 bytes of
// memory per byte of the file). A row keeps no more cells than the header
// has; a header keeps at most kMaxManifestColumns.
TEST(ParseManifest, RegressionALineOfMillionsOfCommasKeepsFewCells) {
  const std::string commas(32 << 20, ',');
  EXPECT_TRUE(Bounded(
      [&] {
        const Manifest m = Parse("path,style\na.bvh,Noh" + commas + "\n");
        return m.rows.size() == 1 && m.rows[0].values.at("style") == "Noh" &&
               m.warnings.empty();
      },
      20, 128));
  EXPECT_TRUE(Bounded(
      [&] {
        const Manifest m = Parse("path,style" + commas + "\na.bvh,Noh\n");
        return m.rows.size() == 1 && m.warnings.size() == 1 &&
               m.warnings[0].find(
                   "m.csv:1: the header has 33554434 columns, "
                   "more than 1000; only the first 1000 are "
                   "read") != std::string::npos;
      },
      20, 128));
  // The count is still said when the extra fields hold text.
  const Manifest m = Parse("path,style\na.bvh,Noh,,,,x\n");
  ASSERT_EQ(m.warnings.size(), 1u) << AllWarnings(m);
  EXPECT_NE(m.warnings[0].find("m.csv:2: 6 fields where the header has 2"),
            std::string::npos)
      << AllWarnings(m);
}

// A quoted field never closed was read again from every later line: a
// manifest of lines `a","` took time quadratic in its length (1.2 MB:
// about 10^11 steps), and made one warning per line.
TEST(ParseManifest, RegressionUnclosedQuotesAreReadOnce) {
  std::string text = "path,style\n\"\n";
  for (int i = 0; i < 200000; ++i) text += "a\",\"\n";
  EXPECT_TRUE(Bounded(
      [&] {
        const Manifest m = Parse(text);
        return m.warnings.size() == kMaxManifestWarnings + 1;
      },
      20, 256));
  // What is read is what the quadratic reading read (the same rows and
  // warnings on the old code).
  Manifest m = Parse("path,style\n\"\na\",\"\na\",\"\na\",\"\nb.bvh,Noh\n");
  ASSERT_EQ(m.rows.size(), 1u) << AllWarnings(m);
  EXPECT_EQ(m.rows[0].pattern, "b.bvh");
  EXPECT_EQ(m.rows[0].line, 6);
  ASSERT_EQ(m.warnings.size(), 4u) << AllWarnings(m);
  for (int i = 0; i < 4; ++i)
    EXPECT_EQ(m.warnings[i].find("m.csv:" + std::to_string(i + 2) +
                                 ": a quoted field is never closed"),
              0u)
        << AllWarnings(m);
  m = Parse(
      "path,style\n\"a.bvh,Noh\nb.bvh,Folk\nc.bvh,\"Kabuki\nd.bvh,Noh\n"
      "\"e.bvh\",Noh\n\"f.bvh\n");
  std::vector<std::string> patterns;
  for (const ManifestRow& r : m.rows) patterns.push_back(r.pattern);
  EXPECT_EQ(patterns,
            (std::vector<std::string>{"a.bvh,Noh\nb.bvh,Folk\nc.bvh,Kabuki",
                                      "d.bvh", "e.bvh"}))
      << AllWarnings(m);
  ASSERT_EQ(m.warnings.size(), 1u) << AllWarnings(m);
  EXPECT_EQ(m.warnings[0].find("m.csv:7: a quoted field is never closed"), 0u)
      << AllWarnings(m);
}

// Whether a quote opens a quoted field was decided by trimming the cell so
// far, again for each quote: a cell of blanks, a letter and many quotes
// took time quadratic in its length.
TEST(ParseManifest, RegressionBlanksBeforeManyQuotesAreLookedAtOnce) {
  const std::string cell =
      std::string(400000, ' ') + "x" + std::string(400000, '"');
  EXPECT_TRUE(Bounded(
      [&] {
        const Manifest m = Parse("path,notes\na.bvh," + cell + "\n");
        return m.rows.size() == 1 && m.warnings.size() == 1;  // too long
      },
      20, 256));
  const Manifest m = Parse("path,notes\na.bvh,  x\"\"y\n");
  ASSERT_EQ(m.rows.size(), 1u) << AllWarnings(m);
  EXPECT_EQ(m.rows[0].values.at("notes"), "x\"\"y");
}

// One warning per bad line: a file of a million bad lines made a million
// messages, each longer than its line.
TEST(ParseManifest, RegressionWarningsAreCappedAndCounted) {
  std::string text = "path,style\n";
  for (int i = 0; i < 5000; ++i) text += ",Noh\n";  // no path
  const Manifest m = Parse(text);
  ASSERT_EQ(m.warnings.size(), kMaxManifestWarnings + 1);
  EXPECT_NE(m.warnings[0].find("m.csv:2: no path"), std::string::npos);
  EXPECT_EQ(m.warnings.back(),
            "m.csv:5001: 4900 more warnings, up to this line, are not shown "
            "(the first 100 are)");
}

// A value of megabytes was copied to every take a glob row names; a path
// longer than any path can be matched nothing, at a cost.
TEST(ParseManifest, RegressionLongValuesAndPathsAreLeftOutWithAWarning) {
  const std::string big(kMaxManifestCellBytes + 1, 'n');
  Manifest m =
      Parse("path,style,notes\na.bvh,Noh," + big + "\nb.bvh,Folk,ok\n");
  ASSERT_EQ(m.rows.size(), 2u) << AllWarnings(m);
  EXPECT_EQ(m.rows[0].values.count("notes"), 0u);
  EXPECT_EQ(m.rows[0].values.at("style"), "Noh");
  EXPECT_EQ(m.rows[1].values.at("notes"), "ok");
  ASSERT_EQ(m.warnings.size(), 1u) << AllWarnings(m);
  EXPECT_NE(m.warnings[0].find("m.csv:2: column 3 (notes) holds 65537 bytes, "
                               "more than the 65536-byte limit; the value is "
                               "ignored"),
            std::string::npos)
      << AllWarnings(m);
  m = Parse("path,style\n\"" + big + "\",Noh\n" +
            std::string(kMaxManifestPathBytes + 1, 'p') + ",Noh\nc.bvh,Noh\n");
  ASSERT_EQ(m.rows.size(), 1u) << AllWarnings(m);
  EXPECT_EQ(m.rows[0].pattern, "c.bvh");
  ASSERT_EQ(m.warnings.size(), 2u) << AllWarnings(m);
  EXPECT_NE(m.warnings[0].find("m.csv:2: column 1 (path) holds 65537 bytes"),
            std::string::npos)
      << AllWarnings(m);
  EXPECT_NE(m.warnings[1].find("m.csv:3: a path of 4097 bytes, longer than "
                               "any path can be (4096); the row is ignored"),
            std::string::npos)
      << AllWarnings(m);
}

// Tags were told apart by comparing each with every one before it: a cell
// of 200,000 tags took 2 x 10^10 comparisons, when the manifest was read
// and again for every take a --tag filter looked at.
TEST(SplitTags, RegressionManyTagsAreSplitInLinearTime) {
  std::string cell;
  for (int i = 0; i < 200000; ++i) cell += "t" + std::to_string(i) + ";";
  cell += "T7;solo";
  EXPECT_TRUE(Bounded(
      [&] {
        const std::vector<std::string> tags = SplitTags(cell);
        const Metadata meta = {{"tags", cell}};
        Result<MetadataFilter> f = MakeFilter({"tags=t199999"}, {"solo", "t5"});
        return tags.size() == 200001 && tags.back() == "solo" && f.ok() &&
               f->Matches(meta, "/a.bvh", "bvh");
      },
      20, 512));
  EXPECT_EQ(SplitTags(" a; B ;;b;A;c "),
            (std::vector<std::string>{"a", "B", "c"}));
}

// `**` tried every split of the path for each `**` in turn: exponential in
// their number (30 of them against 40 folders: about 10^19 tries).
TEST(GlobMatch, RegressionManyDoubleStarsAreMatchedInPolynomialTime) {
  std::string pattern, path;
  for (int i = 0; i < 30; ++i) pattern += "**/";
  for (int i = 0; i < 40; ++i) path += "a/";
  EXPECT_TRUE(Bounded(
      [&] {
        return !GlobMatch(pattern + "x.bvh", path + "y.bvh") &&
               GlobMatch(pattern + "y.bvh", path + "y.bvh");
      },
      20, 256));
  EXPECT_TRUE(GlobMatch("a/**/**/b/*.bvh", "a/x/y/b/t.bvh"));
  EXPECT_TRUE(GlobMatch("a/**/**/b/*.bvh", "a/b/t.bvh"));
  EXPECT_FALSE(GlobMatch("a/**/b", "a/b/c"));
  EXPECT_TRUE(GlobMatch("[]x]y", "]y"));
  EXPECT_TRUE(GlobMatch("[!]x]y", "zx]y"));  // the class is "[!]"
  EXPECT_TRUE(GlobMatch("a[b", "a[b"));
  EXPECT_FALSE(GlobMatch("a/**", "b/c"));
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

// Issue 19, polish: a KEY no take has matched nothing, silently.
TEST(MetadataFilter, RegressionAKeyNoTakeHasIsSaidWithTheNearestColumn) {
  auto check = [](std::vector<std::string> where, std::vector<std::string> tags,
                  std::vector<std::string> columns) {
    Result<MetadataFilter> f = MakeFilter(where, tags);
    EXPECT_TRUE(f.ok()) << f.status().message();
    return CheckFilterColumns(*f, columns);
  };
  const std::vector<std::string> cols = {"style", "performer", "tags"};
  EXPECT_TRUE(
      check({"style=Noh", "path~x", "format=bvh"}, {"solo"}, cols).ok());
  Status st = check({"style=Noh", "Performr=x"}, {}, cols);
  EXPECT_EQ(st.code(), Status::Code::kInvalidArgument);
  EXPECT_EQ(st.message(),
            "--where performr=x: no take has a column 'performr' (did you "
            "mean 'performer'?); the columns are performer, style, tags, and "
            "path and format");
  st = check({"zzz=1"}, {}, cols);
  EXPECT_EQ(st.message(),
            "--where zzz=1: no take has a column 'zzz'; the columns are "
            "performer, style, tags, and path and format");
  st = check({}, {"solo"}, {"style"});
  EXPECT_EQ(st.message(),
            "--tag solo: no take has tags (no manifest gives a tags column); "
            "the columns are style, and path and format");
  st = check({"style=Noh"}, {}, {});
  EXPECT_EQ(st.message(),
            "--where style=Noh: no take has a column 'style'; no take has "
            "metadata yet (a manifest gives it: see kinesphere-index "
            "--help); the keys there are path and format");
  // The server names its parameters its own way; many columns are cut.
  std::vector<std::string> many;
  for (int i = 0; i < 40; ++i) many.push_back("c" + std::to_string(100 + i));
  Result<MetadataFilter> f = MakeFilter({"x=1"}, {});
  st = CheckFilterColumns(*f, many, "where=", "tag=");
  EXPECT_EQ(st.message().rfind("where=x=1: no take has a column 'x'", 0), 0u)
      << st.message();
  EXPECT_NE(st.message().find("c129, and 10 more, and path and format"),
            std::string::npos)
      << st.message();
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

// Regression (issue 24.7): a manifest whose lines end in CR alone (a
// spreadsheet's "CSV (Macintosh)" export) was one line, a header without
// rows, and described nothing without a word.
TEST(ParseManifest, RegressionLinesEndedByCrAloneAreLines) {
  const Manifest m = ParseManifest(
      "path,style,notes\rnoh/a.bvh,Noh,\"two\rlines\"\rfolk/,Folk,\r", "m.csv",
      "/archive");
  EXPECT_TRUE(m.warnings.empty()) << m.warnings.front();
  ASSERT_EQ(m.rows.size(), 2u);
  EXPECT_EQ(m.rows[0].pattern, "noh/a.bvh");
  EXPECT_EQ(m.rows[0].values.at("style"), "Noh");
  EXPECT_EQ(m.rows[0].values.at("notes"), "two\nlines");
  EXPECT_EQ(m.rows[1].line, 4);
  EXPECT_EQ(m.rows[1].values.at("style"), "Folk");
}

}  // namespace
}  // namespace kinesphere
