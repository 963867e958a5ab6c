// The query parameters of kinesphere-serve's requests, parsed in one place:
// the parameters a route takes, and the readers of each kind of value. A
// malformed value and a parameter the route does not take are both
// InvalidArgument (the server's 400), saying which and what is expected.
//
// Pure functions; thread-safe.
#ifndef KINESPHERE_SERVE_PARAMS_H_
#define KINESPHERE_SERVE_PARAMS_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "kinesphere/compare.h"
#include "kinesphere/metadata.h"
#include "kinesphere/status.h"

namespace kinesphere::internal {

// At most this many where= and tag= terms in one request: each costs a
// pass over every take's metadata (issue 24: bounded work per request).
inline constexpr std::size_t kMaxFilterTerms = 32;

class QueryParams {
 public:
  // `query` is the request target after '?', as sent: "a=1&b=x%20y". Names
  // and values are percent-decoded, '+' as a space (as forms send them);
  // a value is everything after its name's first '=' ("where=style=Noh").
  static QueryParams Parse(std::string_view query);

  // InvalidArgument naming the first parameter that is not one of
  // `allowed` (space-separated) and saying which ones `page` takes; or
  // naming one given twice (only where and tag repeat).
  Status Check(std::string_view allowed, const std::string& page) const;

  bool Has(std::string_view name) const;
  // The value of `name` (the only one, after Check); "" when absent.
  std::string Value(std::string_view name) const;
  std::vector<std::string> All(std::string_view name) const;

  const std::vector<std::pair<std::string, std::string>>& items() const {
    return items_;
  }

 private:
  std::vector<std::pair<std::string, std::string>> items_;
};

// ?name=N, whole, in [lo, hi]; absent or empty: `def`.
Result<int> IntParam(const QueryParams& q, const char* name, int def, int lo,
                     int hi);
// ?name=S, a time in seconds (a decimal number from 0 to 10^6, e.g.
// "12.5"); absent or empty: nullopt, or `def`.
Result<std::optional<double>> SecondsParam(const QueryParams& q,
                                           const char* name);
Result<double> SecondsParam(const QueryParams& q, const char* name, double def);
// ?name=1|0|true|false|on|off|yes|no; absent: false.
Result<bool> BoolParam(const QueryParams& q, const char* name);
// ?name=ID, a performance id (a whole number from 1); absent or empty: 0.
Result<std::int64_t> PerformanceIdParam(const QueryParams& q, const char* name);
// ?where=KEY=VALUE|KEY~TEXT and ?tag=TAG, each repeatable (at most
// kMaxFilterTerms in all), all must hold: the CLI's --where and --tag.
Result<MetadataFilter> FilterParam(const QueryParams& q);

// ?by=auto|pose|volume, ?sync=1, ?offset=S (seconds, with sync, within
// +-3600): compare's --by, --sync and --offset.
Result<CompareParams> CompareParamsOf(const QueryParams& q);

// The id in a URL's path segment (digits only, as the route admits); one
// too large for the catalog names nothing: NotFound "no WHAT with id ...".
Result<std::int64_t> PathId(std::string_view digits, const char* what);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SERVE_PARAMS_H_
