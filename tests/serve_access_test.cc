// Tests of who may ask kinesphere-serve (src/serve/access.cc): host names
// against DNS rebinding, the token and its one-time links, the choice a
// network address needs, and the request log's escaping.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <string>

#include "serve/access.h"
#include "test_support.h"

namespace kinesphere::internal {
namespace {

HttpRequest WithHost(const std::string& host) {
  HttpRequest r;
  r.version = "HTTP/1.1";
  r.has_host = true;
  r.host = host;
  return r;
}

// Regression (issue 24, 1): any Host was answered, so a page at
// evil.example made to resolve to 127.0.0.1 could read the archive.
TEST(Access, OnlyTheServersOwnHostNamesAreAccepted) {
  const Access a("127.0.0.1", {"archive.example.edu"}, "");
  for (const char* ok :
       {"127.0.0.1:8080", "127.0.0.1", "localhost:8080", "LOCALHOST",
        "[::1]:8080", "10.1.2.3:80", "archive.example.edu",
        "Archive.Example.EDU:443", "archive.example.edu.", "app.localhost"})
    EXPECT_TRUE(a.HostAllowed(WithHost(ok))) << ok;
  for (const char* bad :
       {"evil.example:8080", "evil.example", "localhost.evil.example",
        "127.0.0.1.evil.example", "", "::1", "[::1", "a b", "x@127.0.0.1",
        "archive.example.edu.evil"})
    EXPECT_FALSE(a.HostAllowed(WithHost(bad))) << bad;
  HttpRequest none;
  none.version = "HTTP/1.1";
  EXPECT_FALSE(a.HostAllowed(none));
  none.version = "HTTP/1.0";
  EXPECT_TRUE(a.HostAllowed(none));
  // --host given as a name is one of the names.
  EXPECT_TRUE(Access("kinesphere.lab", {}, "")
                  .HostAllowed(WithHost("kinesphere.lab:8080")));
  EXPECT_NE(a.AcceptedNames().find("archive.example.edu"), std::string::npos);
}

// Regression (issue 24, 2): --host 0.0.0.0 let anyone who could reach the
// port browse, without a word.
TEST(Access, ANetworkAddressNeedsATokenOrAnExplicitPublic) {
  EXPECT_TRUE(CheckExposure("127.0.0.1", false, false).ok());
  EXPECT_TRUE(CheckExposure("::1", false, false).ok());
  EXPECT_TRUE(CheckExposure("localhost", false, false).ok());
  const Status st = CheckExposure("0.0.0.0", false, false);
  ASSERT_EQ(st.code(), Status::Code::kInvalidArgument);
  EXPECT_NE(st.message().find("--token-file"), std::string::npos);
  EXPECT_NE(st.message().find("--public"), std::string::npos);
  EXPECT_FALSE(CheckExposure("192.168.1.5", false, false).ok());
  EXPECT_TRUE(CheckExposure("0.0.0.0", true, false).ok());
  EXPECT_TRUE(CheckExposure("::", false, true).ok());
}

TEST(Access, TheTokenOrTheSessionCookieIsNeededAndLinksWorkOnce) {
  Access a("127.0.0.1", {}, "s3cret-token-0123456789");
  ASSERT_TRUE(a.needs_token());
  HttpRequest r = WithHost("127.0.0.1");
  EXPECT_FALSE(a.Authorized(r));
  r.authorization = "Bearer wrong-token-0123456789";
  EXPECT_FALSE(a.Authorized(r));
  r.authorization = "Bearer s3cret-token-0123456789";
  EXPECT_TRUE(a.Authorized(r));
  r.authorization = "bearer s3cret-token-0123456789";
  EXPECT_TRUE(a.Authorized(r));
  r.authorization = "Bearer s3cret-token-012345678";  // one short
  EXPECT_FALSE(a.Authorized(r));
  r.authorization.clear();
  r.cookie = "a=b; " + std::string(kSessionCookie) + "=" + a.session();
  EXPECT_TRUE(a.Authorized(r));
  r.cookie = std::string(kSessionCookie) + "=" + a.session() + "x";
  EXPECT_FALSE(a.Authorized(r));
  const std::string once = a.OneTimeKey();
  EXPECT_EQ(once.size(), 32u);
  EXPECT_FALSE(a.UseOneTimeKey("nope"));
  EXPECT_TRUE(a.UseOneTimeKey(once));
  EXPECT_FALSE(a.UseOneTimeKey(once));  // used up
  EXPECT_NE(a.OneTimeKey(), once);
  // Without a token: everyone, and no links.
  Access open("127.0.0.1", {}, "");
  EXPECT_TRUE(open.Authorized(WithHost("127.0.0.1")));
  EXPECT_FALSE(open.UseOneTimeKey(""));
}

TEST(Access, ConstantTimeEqualsComparesWholeStrings) {
  EXPECT_TRUE(ConstantTimeEquals("abc", "abc"));
  EXPECT_FALSE(ConstantTimeEquals("abc", "abd"));
  EXPECT_FALSE(ConstantTimeEquals("abc", "ab"));
  EXPECT_FALSE(ConstantTimeEquals("", "a"));
  EXPECT_TRUE(ConstantTimeEquals("", ""));
  EXPECT_NE(RandomHex(16), RandomHex(16));
}

TEST(ReadTokenFile, WantsASecretOfYourOwn) {
  testing::TempDir dir;
  const std::string path = dir.file("token");
  testing::WriteFile(path, "  s3cret-token-0123456789 \nsecond line\n");
  ::chmod(path.c_str(), 0600);
  Result<std::string> t = ReadTokenFile(path);
  ASSERT_TRUE(t.ok()) << t.status().message();
  EXPECT_EQ(*t, "s3cret-token-0123456789");
  ::chmod(path.c_str(), 0644);
  EXPECT_NE(ReadTokenFile(path).status().message().find("chmod 600"),
            std::string::npos);
  testing::WriteFile(path, "short\n");
  ::chmod(path.c_str(), 0600);
  EXPECT_NE(ReadTokenFile(path).status().message().find("at least 16"),
            std::string::npos);
  EXPECT_EQ(ReadTokenFile(dir.file("none")).status().code(),
            Status::Code::kNotFound);
}

// Regression (issue 24, 3): the raw target went to stderr, so a client's
// ESC sequences, CR and backspaces reached the operator's terminal.
TEST(AccessLogLine, EscapesEveryByteAClientSentAndIsOneLine) {
  HttpRequest r;
  r.client = "127.0.0.2";
  r.method = "GET";
  r.version = "HTTP/1.1";
  r.target = "/\x1b[31mred\r\n\b\"q\\\xff";
  const std::string line = AccessLogLine(r, 404, 123, 0.0012, 0);
  EXPECT_EQ(line,
            "127.0.0.2 - - [01/Jan/1970:00:00:00 +0000] \"GET "
            "/\\x1b[31mred\\x0d\\x0a\\x08\\\"q\\\\\\xff HTTP/1.1\" 404 123 "
            "0.0012");
  for (char c : line) {
    EXPECT_GE(static_cast<unsigned char>(c), 0x20);
    EXPECT_LT(static_cast<unsigned char>(c), 0x7f);
  }
  HttpRequest closed;
  closed.client = "127.0.0.3";
  closed.method = "GET";
  closed.target = "/slow";
  EXPECT_NE(AccessLogLine(closed, 0, 0, 10.0, 0).find("\"GET /slow\" - 0"),
            std::string::npos);
}

}  // namespace
}  // namespace kinesphere::internal
