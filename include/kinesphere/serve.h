// kinesphere-serve: the catalog in a web browser. An HTTP server
// (libmicrohttpd) over one catalog, read-only: it opens the database with
// Catalog::Open without create, which only reads (one connection per
// worker thread), and never writes it or any other file.
//
// Pages (plain HTML, no script; every string from the catalog escaped;
// links relative, so that the pages work under a reverse proxy's prefix):
//   /                             the archive: every performance, sortable
//                                 (?sort=id|path|format|frames|fps|duration|
//                                 keyframes|meta.KEY&desc=1), filtered
//                                 (?q=text on path, format and metadata;
//                                 ?where= and ?tag= as the API)
//   /performances/{id}            the summary: the picture (?max=N key-frames
//                                 drawn, 0 all, at most 1000), the key-frame
//                                 table; when the take has pose descriptors,
//                                 links to each key-frame's similar poses, to
//                                 similar performances and to comparing;
//                                 when not, why not
//   /keyframes/{id}/similar       poses like this one, each result a stick
//                                 figure (?n=&mirror=&exclude_self=)
//   /performances/{id}/similar    other performances of this dance (?n=)
//   /compare?a=ID&b=ID            the comparison of two performances
//                                 (without both ids: a form)
//   /login?once=KEY               with a token: the one-time link that sets
//                                 the session cookie
// JSON, each the same document as the matching kinesphere-query command
// with --format json (the same library function writes both):
//   /api/performances             = list
//   /api/performances/{id}        = summary ID (?all=1: summary ID --all)
//   /api/performances/{id}/svg    = the picture of summary ID --svg
//                                   (?max=N: --max N, 0 all up to 1000)
//   /api/keyframes/{id}/similar   = pose --keyframe ID (?n=&mirror=
//                                   &exclude_self=)
//   /api/performances/{id}/similar = similar ID (?n=)
//   /api/compare?a=ID&b=ID         = compare A B
// The list and the similar answers and pages also take where= and tag=.
//
// Ids are the only thing in a URL that names data; no parameter is ever a
// file path. A malformed parameter, and one the page does not take, is 400
// naming it; an unknown id or page 404; another method than GET or HEAD
// 405; a URL longer than max_url_bytes 414; a request head larger than
// max_head_bytes 414 or 431; a request body 413; a Host the server does not
// answer for 421; a missing or wrong token 401 (or 403 for a used one-time
// link); work beyond a request's budget 413; a full queue, a catalog file
// gone or out of resources 503. Each request reads the catalog in one
// snapshot.
//
// The pose index is kept in memory (PoseIndexCache) and follows the
// catalog: the first query after an indexer commits sees the new state.
// The catalog file itself is looked at before each request: a file moved
// over it (a restored backup) is read from then on, and while none is
// there the server answers 503 saying so.
#ifndef KINESPHERE_SERVE_H_
#define KINESPHERE_SERVE_H_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "kinesphere/status.h"

namespace kinesphere {

struct ServeOptions {
  std::string db_path = "kinesphere.db";
  // A numeric address or a name; a non-loopback one needs token_file or
  // open_to_network (Start refuses it otherwise).
  std::string host = "127.0.0.1";
  int port = 8080;  // 0: any free port (Server::port says)
  int threads = 4;  // workers for ordinary requests, 1 to 256
  // Workers for the heavy requests (comparisons, similar performances),
  // apart so that cheap requests are answered while heavy ones run; 0:
  // max(1, threads / 4).
  int heavy_threads = 0;
  int max_n = 100;  // the largest n a request may ask
  std::size_t max_url_bytes = 2048;

  // Who may ask (serve/access.h): host names accepted besides IP
  // addresses, localhost and the --host; a file holding the token every
  // request must carry; or open to anyone who can reach the port.
  std::vector<std::string> allowed_hosts;
  std::string token_file;
  bool open_to_network = false;

  // Connections (serve/http_server.h): per client address at once; closed
  // after this long silent; the request head must arrive within
  // head_deadline_s; its size at most max_head_bytes.
  int per_client_connections = 16;
  int idle_timeout_s = 5;
  int head_deadline_s = 10;
  std::size_t max_head_bytes = 16 * 1024;

  // Work per request: `similar` compares at most this many of the query's
  // key-frames (spread over its time); a comparison takes at most this many
  // frames per take; a picture draws at most max_figures figures.
  int max_query_keyframes = 200;
  std::int64_t max_compare_frames = 200000;
  // The most key-frames one summary picture draws (?max=0 asks for all:
  // this many, 1 to 1000).
  int max_figures = 1000;

  // One line per request in the common log format (serve/access.h);
  // nullptr: none.
  std::ostream* log = nullptr;
  // Where the next one-time link is written when one is used (with a
  // token); nullptr: nowhere.
  std::ostream* notices = nullptr;
  // Tests only: called on the worker of a similar-poses page between its
  // search and the reading of its figures (a test commits to the catalog
  // there, to see the page read one snapshot).
  std::function<void()> after_pose_search;
};

class Server {
 public:
  // Checks the options, opens the catalog read-only (errors name it),
  // binds host:port and starts serving on background threads. Errors:
  // InvalidArgument for bad options (a network address without a choice of
  // access, a bad token file), NotFound / Database for the catalog, IOError
  // when the address cannot be bound.
  static Result<std::unique_ptr<Server>> Start(const ServeOptions& options);
  ~Server();  // Stop()
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  int port() const;  // the bound port
  // The address to open in a browser: "http://127.0.0.1:8080/" (an IPv6
  // address in brackets; for a wildcard address, this machine's name).
  std::string url() const;
  // With a token: the current one-time link (url() + "login?once=..."); ""
  // without one.
  std::string login_link() const;
  // Blocks until the server stops (Stop from another thread, or never).
  void Wait();
  // Stops accepting, answers what is queued, joins the threads.
  void Stop();
  // How many pose searchers the server has made so far (one per searched
  // set and catalog state; tests use it to see the index follow the
  // catalog), and how many of them were new bases built from the changes
  // (PoseIndexCache::bases_built).
  int indexes_made() const;
  int index_bases_built() const;
  // How many times another file was found at the catalog's path.
  int catalog_files_changed() const;
  // The connections served at once (the descriptor limit's share).
  int max_connections() const;

  struct Impl;

 private:
  explicit Server(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Start, then write "serving <db> on http://host:port/ ..." and who may
// see it to `out` (with a token, the first one-time link), and serve until
// the process is stopped. Returns only on an error (as for Start).
Status Serve(const ServeOptions& options, std::ostream& out);

}  // namespace kinesphere

#endif  // KINESPHERE_SERVE_H_
