// kinesphere-serve: browse and search a Kinesphere catalog in a web browser.
//
// Exit codes: 2 usage error, missing or unusable catalog, a bad token file,
// or an address that cannot be bound (the message says which). While it
// serves it does not exit; stop it with Ctrl-C (it writes nothing, so there
// is nothing to lose).
#include <malloc.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "cli/cli_errors.h"
#include "kinesphere/serve.h"
#include "kinesphere/version.h"

namespace {

// The program's description, examples, bounds and exit statuses (--help).
void Describe(CLI::App& app) {
  app.description(
      "Serve a Kinesphere catalog (made by kinesphere-index) to a web "
      "browser: the archive, each performance's summary picture and "
      "key-frames, poses like a key-frame, performances like a "
      "performance and where else a phrase of a take is danced, and the "
      "same answers as JSON under /api/. Read-only: "
      "it never writes the catalog or any other file.\n\n"
      "Who can see the archive: by default only this machine (127.0.0.1). "
      "Beyond it (--host 0.0.0.0 or an address of the network) you must "
      "choose: --token-file FILE (every visitor needs the secret in FILE; "
      "browsers get in through one-time links the server prints) or "
      "--public (anyone who can reach the port). Pages are answered only "
      "for this server's own names (IP addresses, localhost, --host, and "
      "--allow-host NAME), so that no other web site can read them through "
      "a visitor's browser.");
  app.footer(
      "Examples:\n"
      "  kinesphere-serve --db archive.db            # http://127.0.0.1:8080/\n"
      "  kinesphere-serve --db archive.db --host 0.0.0.0 --token-file "
      "~/.kinesphere-token\n"
      "  kinesphere-serve --db archive.db --host 0.0.0.0 --public --port 9000\n"
      "  head -c 24 /dev/urandom | base64 > ~/.kinesphere-token; chmod 600 "
      "~/.kinesphere-token\n\n"
      "Pages: / (the archive; ?q= ?sort= ?where= ?tag=), /performances/ID,\n"
      "/keyframes/ID/similar, /performances/ID/similar, /compare?a=ID&b=ID.\n"
      "JSON (the documents of kinesphere-query ... --format json):\n"
      "/api/performances, /api/performances/ID, /api/performances/ID/svg,\n"
      "/api/keyframes/ID/similar?n=&mirror=&exclude_self=,\n"
      "/api/performances/ID/similar?n=, /api/compare?a=&b=,\n"
      "/api/performances/ID/curve (curve ID). The player's data:\n"
      "/api/performances/ID/motion?fps=&points= (binary, see the README).\n"
      "The list and the similar answers take where=KEY=VALUE,\n"
      "where=KEY~TEXT and tag=TAG (repeatable), as --where and --tag:\n"
      "/api/performances?tag=solo.\n"
      "A parameter a page does not take is an error (400) naming it.\n\n"
      "Bounds: a connection silent for 5 s is closed, a request's head must "
      "arrive within 10 s and fit in 16 KiB, at most --per-client "
      "connections per client address; comparisons and similar "
      "performances run on their own --heavy-threads, each bounded "
      "(--max-compare-frames, --max-query-keyframes); a full queue is a "
      "503.\n\n"
      "Behind a TLS reverse proxy (nginx) with its own authentication, "
      "keep the default 127.0.0.1 and see the README's recipe; the pages "
      "work under a path prefix.\n\n"
      "Exit status: 2 usage error, missing or unusable catalog, bad token "
      "file, or an address that cannot be bound.");
}

// The options, into `o` (and -q into `quiet`).
void AddOptions(CLI::App& app, kinesphere::ServeOptions* o, bool* quiet) {
  app.set_version_flag(
      "--version", "kinesphere-serve " + std::string(kinesphere::Version()));
  app.add_option("--db", o->db_path,
                 "the catalog (default: $KINESPHERE_DB, else kinesphere.db)")
      ->envname("KINESPHERE_DB");
  app.add_option("--host", o->host,
                 "the address to listen on: 127.0.0.1 (this machine), "
                 "0.0.0.0 or :: (every network of this machine), or one "
                 "address; beyond loopback, --token-file or --public is "
                 "needed")
      ->capture_default_str();
  app.add_option("--port", o->port, "the TCP port (0: any free one)")
      ->check(kinesphere::cli::WholeNumber(0, 65535))
      ->capture_default_str();
  app.add_option("--threads", o->threads,
                 "polling threads, each holding its share of the "
                 "connections and answering their ordinary requests (one "
                 "read-only database connection each)")
      ->check(kinesphere::cli::WholeNumber(1, 256))
      ->capture_default_str();
  app.add_option("--heavy-threads", o->heavy_threads,
                 "comparisons and similar performances served at once, apart "
                 "from the others (0: a quarter of --threads, at least 1)")
      ->check(kinesphere::cli::WholeNumber(0, 64))
      ->capture_default_str();
  app.add_option("--max-n", o->max_n, "the most results a request may ask")
      ->check(kinesphere::cli::WholeNumber(1, 1000))
      ->capture_default_str();
  app.add_option("--allow-host", o->allowed_hosts,
                 "a host name the server also answers for (a name in the "
                 "URL visitors use, e.g. archive.example.edu); repeatable")
      ->allow_extra_args(false);
  app.add_option("--token-file", o->token_file,
                 "a file holding the secret every request must carry (its "
                 "first line, at least 16 characters, readable by you "
                 "alone): 'Authorization: Bearer TOKEN', or the cookie a "
                 "one-time link sets");
  app.add_flag("--public", o->open_to_network,
               "with a network --host and no --token-file: anyone who can "
               "reach the port may browse the archive");
  app.add_option("--per-client", o->per_client_connections,
                 "connections one client address may hold at once")
      ->check(kinesphere::cli::WholeNumber(1, 1024))
      ->capture_default_str();
  app.add_option("--max-query-keyframes", o->max_query_keyframes,
                 "similar performances: at most this many of the query's "
                 "key poses are compared (spread over its time)")
      ->check(kinesphere::cli::WholeNumber(1, 100000))
      ->capture_default_str();
  app.add_option("--max-compare-frames", o->max_compare_frames,
                 "comparisons and the player's motion: takes of at most "
                 "this many frames (each is read again from its file)")
      ->check(kinesphere::cli::WholeNumber(2, 1000000000))
      ->capture_default_str();
  app.add_flag("-q,--quiet", *quiet,
               "no line per request on stderr (by default one per request, "
               "in the common log format with the duration in seconds)");
}

}  // namespace

int main(int argc, char** argv) {
  // A request that reads a take again (the player's motion, a comparison)
  // allocates and frees its buffers (the file's bytes, the positions, the
  // answer: tens of megabytes) once per request; kept in the heap rather
  // than mmap'ed and unmapped each time, the next such request reuses the
  // pages instead of faulting them in anew (as kinesphere-index does).
#ifdef M_MMAP_THRESHOLD
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
#endif
  CLI::App app{"", "kinesphere-serve"};
  Describe(app);
  kinesphere::ServeOptions o;
  bool quiet = false;
  AddOptions(app, &o, &quiet);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return kinesphere::cli::ReportParseError(app, e, argc, argv);
  }
  if (!quiet) o.log = &std::cerr;
  const kinesphere::Status st = kinesphere::Serve(o, std::cout);
  if (!st.ok()) {
    std::fprintf(stderr, "kinesphere-serve: %s\n", st.message().c_str());
    return 2;
  }
  return 0;
}
