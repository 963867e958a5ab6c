// kinesphere-serve's routes: one named handler per page and API, each
// page and its API twin calling one function that returns the answer
// (serve/handlers.cc). A handler gets the request's parsed parameters and
// its catalog connection, inside the one read snapshot the request holds
// (Catalog::ReadScope, nested by the functions it calls), and returns the
// whole response: the page or document, or the error in the page's or the
// API's form.
#ifndef KINESPHERE_SERVE_HANDLERS_H_
#define KINESPHERE_SERVE_HANDLERS_H_

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

#include "kinesphere/catalog.h"
#include "kinesphere/pose_search.h"
#include "kinesphere/status.h"
#include "serve/http_server.h"
#include "serve/motion_data.h"
#include "serve/pages.h"
#include "serve/params.h"

namespace kinesphere::internal {

// The bounds on one request's work (issue 24), and what the pages show.
struct ServeSettings {
  std::string db_name;  // the catalog's file name, for the archive's title
  int max_n = 100;      // the most results a request may ask
  // `similar` compares at most this many of the query's key-frames
  // (SimilarOptions::max_query_keyframes).
  int max_query_keyframes = 200;
  // A comparison reads both takes again from their files: each at most
  // this many frames (the memory it costs grows with them).
  std::int64_t max_compare_frames = 200000;
  // The most figures one picture draws (?max=0 asks for all: this many).
  int max_figures = 1000;
  // /api/performances/ID/curve answers takes of at most this many frames
  // (about 60 bytes of JSON a frame: 30 MB at the bound).
  std::int64_t max_curve_frames = 500000;
  // /api/performances/ID/motion reads the take's file (at most
  // max_compare_frames frames, as a comparison) and sends at most this
  // many bytes (a 10-minute take at 120 fps is about 11 MB).
  std::size_t max_motion_bytes = 32u << 20;
  std::function<void()> after_pose_search;  // ServeOptions' (tests)
};

struct RouteContext {
  const HttpRequest& request;
  const QueryParams& params;
  std::int64_t id = 0;  // the id in the path (0: none)
  PageContext page;
  const ServeSettings& settings;
  PoseIndexCache* cache = nullptr;
  Catalog& catalog;
  MotionCache* motion_cache = nullptr;  // the motion API's answers
};

struct Route {
  const char* pattern;  // "/performances/#/similar": '#' is an id
  const char* what;     // what the id names ("performance", "key-frame")
  const char* params;   // the parameters it takes, space-separated
  Work work;            // kCheap or kHeavy
  HttpResponse (*serve)(RouteContext& c);
};

// The route of `path`, with its id's digits in `*id` (nullptr for none).
const Route* FindRoute(std::string_view path, std::string_view* id);

bool IsApiPath(std::string_view path);
// The HTTP status of a Status: NotFound 404, InvalidArgument 400, else 500.
int HttpStatusOf(const Status& st);
// An error as the API's JSON ({"error": ..., "status": N}) or as a page.
HttpResponse ErrorResponse(const HttpRequest& r, int status,
                           const std::string& message);
// The headers every answer carries (no sniffing, no caching, the CSP).
void AddCommonHeaders(HttpResponse* r);

// Whether a take's poses can be searched (and compared), and why not, in
// words a person reads: no descriptors (from the summary's reason), or
// descriptors of an older version than the catalog's searched one.
Searchability PoseSearchability(const PerformanceSummary& summary,
                                int searched_version);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SERVE_HANDLERS_H_
