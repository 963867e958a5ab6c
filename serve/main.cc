// kinesphere-serve: browse and search a Kinesphere catalog in a web browser.
//
// Exit codes: 2 usage error, missing or unusable catalog, or an address
// that cannot be bound (the message says which). While it serves it does
// not exit; stop it with Ctrl-C (it writes nothing, so there is nothing to
// lose).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "kinesphere/serve.h"

int main(int argc, char** argv) {
  CLI::App app{
      "Serve a Kinesphere catalog (made by kinesphere-index) to a web "
      "browser: the archive, each performance's summary picture and "
      "key-frames, poses like a key-frame and performances like a "
      "performance, and the same answers as JSON under /api/. Read-only: "
      "it never writes the catalog or any other file.",
      "kinesphere-serve"};
  app.footer(
      "Examples:\n"
      "  kinesphere-serve --db archive.db            # http://127.0.0.1:8080/\n"
      "  kinesphere-serve --db archive.db --host 0.0.0.0 --port 9000 "
      "--threads 8\n\n"
      "Pages: / (the archive), /performances/ID, /keyframes/ID/similar,\n"
      "/performances/ID/similar, /compare?a=ID&b=ID. JSON (the documents of\n"
      "kinesphere-query ... --format json): /api/performances,\n"
      "/api/performances/ID, /api/performances/ID/svg,\n"
      "/api/keyframes/ID/similar?n=&mirror=&exclude_self=,\n"
      "/api/performances/ID/similar?n=, /api/compare?a=&b=. The list and the\n"
      "similar answers take where=KEY=VALUE, where=KEY~TEXT and tag=TAG\n"
      "(repeatable), as --where and --tag: /api/performances?tag=solo\n\n"
      "Exit status: 2 usage error, missing or unusable catalog, or an "
      "address that cannot be bound.");
  kinesphere::ServeOptions o;
  app.add_option("--db", o.db_path, "the catalog")->capture_default_str();
  app.add_option("--host", o.host,
                 "the address to listen on (0.0.0.0: every network of this "
                 "machine; anyone who can reach it can browse the archive)")
      ->capture_default_str();
  app.add_option("--port", o.port, "the TCP port (0: any free one)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  app.add_option("--threads", o.threads,
                 "requests served at once (one read-only database connection "
                 "each)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  app.add_option("--max-n", o.max_n, "the most results a request may ask")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  bool quiet = false;
  app.add_flag("-q,--quiet", quiet, "no line per request on stderr");
  CLI11_PARSE(app, argc, argv);
  if (!quiet) o.log = &std::cerr;
  const kinesphere::Status st = kinesphere::Serve(o, std::cout);
  if (!st.ok()) {
    std::fprintf(stderr, "kinesphere-serve: %s\n", st.message().c_str());
    return 2;
  }
  return 0;
}
