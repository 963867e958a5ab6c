// Tests of kinesphere-serve's request parameters (src/serve/params.cc).
#include <gtest/gtest.h>

#include <string>

#include "serve/params.h"

namespace kinesphere::internal {
namespace {

TEST(QueryParams, DecodesNamesAndValuesAndKeepsEveryEqualsSignOfAValue) {
  const QueryParams q =
      QueryParams::Parse("where=style%3DNoh&where=style=Noh&q=a+b%20c&&x");
  ASSERT_EQ(q.items().size(), 4u);
  EXPECT_EQ(q.All("where"),
            (std::vector<std::string>{"style=Noh", "style=Noh"}));
  EXPECT_EQ(q.Value("q"), "a b c");
  EXPECT_TRUE(q.Has("x"));
  EXPECT_EQ(q.Value("x"), "");
  EXPECT_FALSE(q.Has("y"));
}

// Regression (issue 19, 6): an unknown parameter was ignored, on every page
// and API; it is a 400 naming it and what the page takes.
TEST(QueryParams, AnUnknownOrRepeatedParameterIsNamed) {
  const Status unknown =
      QueryParams::Parse("n=3&mirorr=1").Check("n mirror", "/keyframes/#");
  ASSERT_EQ(unknown.code(), Status::Code::kInvalidArgument);
  EXPECT_NE(unknown.message().find("unknown parameter 'mirorr'"),
            std::string::npos)
      << unknown.message();
  EXPECT_NE(unknown.message().find("takes n, mirror"), std::string::npos);
  const Status twice = QueryParams::Parse("n=3&n=4").Check("n", "/x");
  EXPECT_NE(twice.message().find("n is given more than once"),
            std::string::npos);
  EXPECT_TRUE(QueryParams::Parse("tag=a&tag=b&where=k=v&where=j~w")
                  .Check("where tag", "/")
                  .ok());
  EXPECT_NE(QueryParams::Parse("a=1")
                .Check("", "/api/x")
                .message()
                .find("takes none"),
            std::string::npos);
  // A hostile name is escaped and cut in the message.
  const Status hostile =
      QueryParams::Parse("%1b%5b31m" + std::string(100, 'x') + "=1")
          .Check("n", "/");
  EXPECT_EQ(hostile.message().find('\x1b'), std::string::npos);
  EXPECT_LT(hostile.message().size(), 120u);
}

TEST(QueryParams, ValuesAreCheckedAndSayWhatIsExpected) {
  const QueryParams q = QueryParams::Parse(
      "n=abc&m=7&b=maybe&t=on&id=0&big=99999999999999999999&e=");
  EXPECT_NE(IntParam(q, "n", 10, 1, 100)
                .status()
                .message()
                .find("n must be a whole number from 1 to 100"),
            std::string::npos);
  EXPECT_EQ(*IntParam(q, "m", 10, 1, 100), 7);
  EXPECT_EQ(*IntParam(q, "e", 10, 1, 100), 10);       // empty: the default
  EXPECT_EQ(*IntParam(q, "absent", 10, 1, 100), 10);  // absent too
  EXPECT_FALSE(IntParam(q, "m", 10, 1, 5).ok());
  EXPECT_FALSE(BoolParam(q, "b").ok());
  EXPECT_TRUE(*BoolParam(q, "t"));
  EXPECT_FALSE(*BoolParam(q, "absent"));
  EXPECT_FALSE(PerformanceIdParam(q, "id").ok());
  EXPECT_FALSE(PerformanceIdParam(q, "big").ok());
  EXPECT_EQ(*PerformanceIdParam(q, "absent"), 0);
}

TEST(QueryParams, FiltersAreTheCliTermsAndBounded) {
  Result<MetadataFilter> f =
      FilterParam(QueryParams::Parse("where=style=Noh&tag=solo"));
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->Describe(), "style=Noh, tag solo");
  EXPECT_NE(FilterParam(QueryParams::Parse("where=style"))
                .status()
                .message()
                .find("KEY=VALUE"),
            std::string::npos);
  std::string many = "tag=a";
  for (std::size_t i = 0; i < kMaxFilterTerms; ++i) many += "&tag=a";
  EXPECT_FALSE(FilterParam(QueryParams::Parse(many)).ok());
}

TEST(PathId, AnIdTooLargeNamesNothing) {
  EXPECT_EQ(*PathId("42", "performance"), 42);
  const Result<std::int64_t> big = PathId("99999999999999999999", "key-frame");
  ASSERT_FALSE(big.ok());
  EXPECT_EQ(big.status().code(), Status::Code::kNotFound);
  EXPECT_NE(big.status().message().find("no key-frame with id"),
            std::string::npos);
}

}  // namespace
}  // namespace kinesphere::internal
