// kinesphere-serve: the catalog in a web browser. A small HTTP server
// (cpp-httplib) over one catalog, read-only: it opens the database with
// Catalog::Open without create, which only reads (one connection per worker
// thread), and never writes it or any other file.
//
// Pages (plain HTML, no script; every string from the catalog escaped):
//   /                             the archive: every performance, sortable
//                                 (?sort=id|path|format|frames|fps|duration|
//                                 keyframes&desc=1), filtered (?q=text on
//                                 path and format)
//   /performances/{id}            the summary: the picture (?max=N key-frames
//                                 drawn), the key-frame table, links to each
//                                 key-frame's similar poses and to similar
//                                 performances
//   /keyframes/{id}/similar       poses like this one, each result a stick
//                                 figure (?n=&mirror=&exclude_self=)
//   /performances/{id}/similar    other performances of this dance (?n=)
//   /compare?a=ID&b=ID            the comparison of two performances
//                                 (without both ids: a form)
// JSON, each the same document as the matching kinesphere-query command
// with --format json (the same library function writes both):
//   /api/performances             = list
//   /api/performances/{id}        = summary ID (?all=1: summary ID --all)
//   /api/performances/{id}/svg    = the picture of summary ID --svg
//                                   (?max=N: --max N)
//   /api/keyframes/{id}/similar   = pose --keyframe ID (?n=&mirror=
//                                   &exclude_self=)
//   /api/performances/{id}/similar = similar ID (?n=)
//   /api/compare?a=ID&b=ID         = compare A B
//
// Ids are the only thing in a URL that names data; no parameter is ever a
// file path. A malformed parameter is 400 with a message, an unknown id or
// page 404, a URL longer than max_url_bytes 414, a request body larger than
// max_body_bytes 413; only GET and HEAD are served. The pose index is kept
// in memory (PoseIndexCache) and follows the catalog: the first query after
// an indexer commits sees the new state. Work per request is bounded by the
// caps (n at most max_n, the picture at most 1000 figures); there is no
// other time limit on computing an answer.
#ifndef KINESPHERE_SERVE_H_
#define KINESPHERE_SERVE_H_

#include <cstddef>
#include <memory>
#include <ostream>
#include <string>

#include "kinesphere/status.h"

namespace kinesphere {

struct ServeOptions {
  std::string db_path = "kinesphere.db";
  std::string host = "127.0.0.1";  // 0.0.0.0 to share on a network
  int port = 8080;                 // 0: any free port (Server::port says)
  int threads = 4;                 // worker threads, 1 to 256
  int max_n = 100;                 // the largest n a request may ask
  std::size_t max_url_bytes = 2048;
  std::size_t max_body_bytes = 4096;
  // Reading a request and writing a response each time out after this.
  int io_timeout_s = 5;
  // One line per request ("GET /path 200 1.2 ms"); nullptr: none.
  std::ostream* log = nullptr;
};

class Server {
 public:
  // Checks the options, opens the catalog read-only (errors name it),
  // binds host:port and starts serving on a background thread. Errors:
  // InvalidArgument for bad options, NotFound / Database for the catalog,
  // IOError when the address cannot be bound.
  static Result<std::unique_ptr<Server>> Start(const ServeOptions& options);
  ~Server();  // Stop()
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  int port() const;  // the bound port
  // Blocks until the server stops (Stop from another thread, or never).
  void Wait();
  // Stops accepting, finishes the requests in progress, joins the threads.
  void Stop();
  // How many pose searchers the server has made so far (one per searched
  // set and catalog state; tests use it to see the index follow the
  // catalog), and how many of them were new bases built from the changes
  // (PoseIndexCache::bases_built).
  int indexes_made() const;
  int index_bases_built() const;

  struct Impl;

 private:
  explicit Server(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Start, then write "serving <db> on http://host:port/" to `out`, and serve
// until the process is stopped. Returns only on an error (as for Start).
Status Serve(const ServeOptions& options, std::ostream& out);

}  // namespace kinesphere

#endif  // KINESPHERE_SERVE_H_
