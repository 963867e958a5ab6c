// HTML pages of kinesphere-serve (serve/pages.h).
#include "serve/pages.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>
#include <string_view>
#include <utility>

#include "kinesphere/keyframes.h"
#include "kinesphere/metadata.h"
#include "render/svg_text.h"
#include "util/text_output.h"

namespace kinesphere::internal {
namespace {

constexpr const char* kStyle = R"(
body { font-family: DejaVu Sans, Verdana, sans-serif; margin: 1.2em 2em;
       color: #222; }
h1 { font-size: 1.35em; word-break: break-all; }
table { border-collapse: collapse; margin: 0.8em 0; }
th, td { padding: 0.25em 0.7em; border-bottom: 1px solid #e4e4e4;
         text-align: left; }
td.num, th.num { text-align: right; font-variant-numeric: tabular-nums; }
th a { color: inherit; }
nav { margin-bottom: 1em; }
nav a { margin-right: 1.2em; }
.facts { color: #555; }
.note { color: #a04000; }
.results { display: flex; flex-wrap: wrap; gap: 12px; }
.result, .query { border: 1px solid #e4e4e4; border-radius: 4px;
                  padding: 6px 10px; background: #fafafa; }
.result p, .query p { margin: 0.2em 0; font-size: 0.9em; }
.far { opacity: 0.6; }
form { margin: 0.8em 0; }
.picture svg { max-width: 100%; height: auto; }
td.meta { max-width: 16em; overflow: hidden; text-overflow: ellipsis;
          white-space: nowrap; }
dl.metadata { display: grid; grid-template-columns: max-content auto;
              gap: 0.15em 1em; margin: 0.6em 0; }
dl.metadata dt { color: #555; }
dl.metadata dd { margin: 0; }
)";

std::string Head(const std::string& title) {
  return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta "
         "charset=\"utf-8\">\n<meta name=\"viewport\" "
         "content=\"width=device-width, initial-scale=1\">\n<title>" +
         Html(title) + " \xE2\x80\x94 Kinesphere</title>\n<style>" + kStyle +
         "</style>\n</head>\n<body>\n<nav><a href=\"/\">Archive</a></nav>\n";
}

constexpr const char* kTail = "</body>\n</html>\n";

std::string Lower(std::string s) {
  for (char& c : s)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string PerfLink(std::int64_t id, const std::string& path) {
  return "<a href=\"/performances/" + std::to_string(id) + "\">" + Html(path) +
         "</a>";
}

std::string Checked(bool b) { return b ? " checked" : ""; }

// A filter as the query parameters that give it: ("where", "KEY=VALUE" or
// "KEY~TEXT") and ("tag", TAG), in order.
std::vector<std::pair<std::string, std::string>> FilterTerms(
    const MetadataFilter& f) {
  std::vector<std::pair<std::string, std::string>> terms;
  for (const MetadataFilter::Condition& c : f.where)
    terms.emplace_back("where", c.Text());
  for (const std::string& t : f.tags) terms.emplace_back("tag", t);
  return terms;
}

// A query parameter's value: RFC 3986's unreserved characters as they are,
// every other byte %XX.
std::string UrlEncode(std::string_view v) {
  static const char kHex[] = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : v) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
      out += static_cast<char>(c);
    } else {
      out += '%';
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  return out;
}

// The filter's hidden form fields (so that a new search keeps it), and
// what it keeps, for a page of answers.
std::string FilterFields(const MetadataFilter& f) {
  std::string out;
  for (const auto& [name, value] : FilterTerms(f))
    out += "<input type=\"hidden\" name=\"" + name + "\" value=\"" +
           Html(value) + "\">";
  return out;
}
std::string FilterNote(const std::string& described, int performances) {
  if (described.empty()) return "";
  return "<p class=\"note\">only the performances that match " +
         Html(described) + " (" + std::to_string(performances) + ")</p>\n";
}
// "&amp;where=..&amp;tag=.." for a link.
std::string FilterQuery(const MetadataFilter& f) {
  std::string out;
  for (const auto& [name, value] : FilterTerms(f))
    out += "&amp;" + name + "=" + UrlEncode(value);
  return out;
}

}  // namespace

std::string Html(std::string_view s) { return EscapeXml(SanitizeText(s)); }

std::vector<PerformanceRecord> ArchiveRows(std::vector<PerformanceRecord> all,
                                           const ArchiveView& v) {
  std::vector<PerformanceRecord> rows;
  const std::string f = Lower(v.filter);
  for (PerformanceRecord& p : all) {
    bool in = f.empty() || Lower(p.path).find(f) != std::string::npos ||
              Lower(p.format).find(f) != std::string::npos;
    for (const auto& [key, value] : p.metadata)
      in = in || Lower(value).find(f) != std::string::npos;
    if (in) rows.push_back(std::move(p));
  }
  const auto key_less = [&](const PerformanceRecord& a,
                            const PerformanceRecord& b) {
    if (v.sort == "path") return a.path < b.path;
    if (v.sort == "format") return a.format < b.format;
    if (v.sort == "frames") return a.frames < b.frames;
    if (v.sort == "fps") return a.fps < b.fps;
    if (v.sort == "duration") return a.duration_s() < b.duration_s();
    if (v.sort == "keyframes")
      return a.selected_keyframes < b.selected_keyframes;
    if (v.sort.rfind("meta.", 0) == 0) {
      const std::string key = v.sort.substr(5);
      auto x = a.metadata.find(key), y = b.metadata.find(key);
      // Takes without the value last.
      if (x == a.metadata.end() || y == b.metadata.end())
        return x != a.metadata.end() && y == b.metadata.end();
      return x->second < y->second;
    }
    return a.id < b.id;
  };
  std::stable_sort(rows.begin(), rows.end(),
                   [&](const PerformanceRecord& a, const PerformanceRecord& b) {
                     return v.descending ? key_less(b, a) : key_less(a, b);
                   });
  return rows;
}

std::string ArchivePage(const std::string& db_name,
                        const std::vector<PerformanceRecord>& all,
                        const ArchiveView& v) {
  const std::vector<PerformanceRecord> rows = ArchiveRows(all, v);
  std::ostringstream s;
  s << Head("Archive") << "<h1>Archive " << Html(db_name) << "</h1>\n"
    << "<p class=\"facts\">" << all.size() << " performances";
  if (!v.filter.empty()) s << ", " << rows.size() << " matching";
  s << ".</p>\n<form method=\"get\" action=\"/\"><label>Filter on path, "
       "format and metadata: <input type=\"search\" name=\"q\" value=\""
    << Html(v.filter) << "\"></label> <input type=\"hidden\" name=\"sort\" "
    << "value=\"" << Html(v.sort) << "\"><button>Filter</button></form>\n";
  // Sort links: a column's link sorts by it, ascending, or descending when
  // it is already the ascending sort.
  const auto header = [&](const char* key, const char* label, bool num) {
    const bool current = v.sort == key;
    std::string href = std::string("/?sort=") + key;
    if (current && !v.descending) href += "&amp;desc=1";
    if (!v.filter.empty()) href += "&amp;q=" + UrlEncode(v.filter);
    std::string arrow;
    if (current) arrow = v.descending ? " \xE2\x96\xBC" : " \xE2\x96\xB2";
    return std::string("<th") + (num ? " class=\"num\"" : "") + "><a href=\"" +
           href + "\">" + label + arrow + "</a></th>";
  };
  s << "<table class=\"archive\">\n<thead><tr>" << header("id", "id", true)
    << header("path", "path", false) << header("format", "format", false)
    << header("frames", "frames", true) << header("fps", "fps", true)
    << header("duration", "duration (s)", true)
    << header("keyframes", "key-frames", true);
  // The metadata columns the archive has (notes are on the summary page).
  std::vector<std::string> keys;
  for (const PerformanceRecord& p : all)
    for (const auto& [key, value] : p.metadata)
      if (key != "notes") keys.push_back(key);
  keys = OrderMetadataKeys(std::move(keys));
  for (const std::string& key : keys)
    s << header(("meta." + key).c_str(), Html(key).c_str(), false);
  s << "</tr></thead>\n<tbody>\n";
  for (const PerformanceRecord& p : rows) {
    s << "<tr class=\"performance\"><td class=\"num\">" << p.id << "</td><td>"
      << PerfLink(p.id, p.path) << "</td><td>" << Html(p.format)
      << "</td><td class=\"num\">" << p.frames << "</td><td class=\"num\">"
      << Fixed(p.fps, 2) << "</td><td class=\"num\">"
      << Fixed(p.duration_s(), 2) << "</td><td class=\"num\">"
      << p.selected_keyframes << "</td>";
    for (const std::string& key : keys) {
      auto it = p.metadata.find(key);
      s << "<td class=\"meta\">"
        << (it == p.metadata.end() ? "" : Html(it->second)) << "</td>";
    }
    s << "</tr>\n";
  }
  s << "</tbody>\n</table>\n"
    << "<p class=\"facts\">JSON: <a href=\"/api/performances\">"
       "/api/performances</a></p>\n"
    << kTail;
  return s.str();
}

std::string PerformancePage(const PerformanceSummary& sum,
                            const std::string& svg, int max) {
  const PerformanceRecord& p = sum.performance;
  std::ostringstream s;
  const std::string id = std::to_string(p.id);
  s << Head(p.path) << "<h1>" << Html(p.path) << "</h1>\n<p class=\"facts\">"
    << "performance " << id << ": " << Html(p.format) << ", " << p.frames
    << " frames at " << Fixed(p.fps, 2) << " fps (" << Fixed(p.duration_s(), 2)
    << " s), " << p.points << " body points; unit " << Html(p.unit) << " ("
    << Html(p.unit_source) << "), up " << Html(p.up) << "; "
    << p.selected_keyframes << " key-frames selected of " << p.keyframes
    << " raw volume extrema.</p>\n";
  if (!p.metadata.empty()) {
    s << "<dl class=\"metadata\">\n";
    std::vector<std::string> keys;
    for (const auto& [key, value] : p.metadata) keys.push_back(key);
    for (const std::string& key : OrderMetadataKeys(keys))
      s << "<dt>" << Html(key) << "</dt><dd>" << Html(p.metadata.at(key))
        << "</dd>\n";
    s << "</dl>\n";
  }
  for (const std::string& w : p.warnings)
    s << "<p class=\"note\">warning: " << Html(w) << "</p>\n";
  s << "<p><a class=\"similar-performances\" href=\"/performances/" << id
    << "/similar\">Other performances of this dance</a> \xC2\xB7 <a "
       "href=\"/compare?a="
    << id
    << "\">Compare with another take</a> \xC2\xB7 JSON: <a "
       "href=\"/api/performances/"
    << id << "\">summary</a> \xC2\xB7 <a href=\"/api/performances/" << id
    << "/svg?max=" << max << "\">picture (SVG)</a></p>\n"
    << "<form method=\"get\"><label>Figures drawn (0: all): <input "
       "type=\"number\" name=\"max\" min=\"0\" max=\"1000\" value=\""
    << max << "\"></label> <button>Draw</button></form>\n"
    << "<div class=\"picture\">\n";
  // The SVG document without its XML declaration, inline.
  const std::size_t at = svg.find("<svg");
  s << (at == std::string::npos ? svg : svg.substr(at)) << "</div>\n";
  s << "<h2>Key-frames</h2>\n<table class=\"keyframes\">\n<thead><tr><th "
       "class=\"num\">id</th><th class=\"num\">frame</th><th "
       "class=\"num\">time (s)</th><th>kind</th><th class=\"num\">volume "
       "(L)</th><th class=\"num\">floor hull (m\xC2\xB2)</th><th "
       "class=\"num\">height (m)</th><th class=\"num\">prominence "
       "(L)</th><th></th></tr></thead>\n<tbody>\n";
  for (const KeyframeRecord& k : sum.keyframes) {
    s << "<tr class=\"keyframe\"><td class=\"num\">" << k.id
      << "</td><td class=\"num\">" << k.frame << "</td><td class=\"num\">"
      << Fixed(k.time_s, 3) << "</td><td>" << ExtremumKindName(k.kind)
      << "</td><td class=\"num\">" << Fixed(k.volume_l, 1)
      << "</td><td class=\"num\">" << Fixed(k.area_m2, 3)
      << "</td><td class=\"num\">" << Fixed(k.height_m, 3)
      << "</td><td class=\"num\">" << Fixed(k.prominence_l, 1)
      << "</td><td><a href=\"/keyframes/" << k.id
      << "/similar\">similar poses</a></td></tr>\n";
  }
  s << "</tbody>\n</table>\n" << kTail;
  return s.str();
}

std::string KeyframeSimilarPage(const KeyframeRecord& q,
                                const PerformanceRecord& qp,
                                const std::string& query_svg,
                                const PoseAnswer& a,
                                const std::vector<PoseResultView>& results,
                                const PoseQueryOptions& o, int max_n) {
  std::ostringstream s;
  const std::string id = std::to_string(q.id);
  s << Head("Poses like key-frame " + id) << "<h1>Poses like key-frame " << id
    << "</h1>\n";
  for (const std::string& n : a.notes)
    s << "<p class=\"note\">" << Html(n) << "</p>\n";
  s << FilterNote(a.filter, a.filter_performances) << "<form method=\"get\">"
    << FilterFields(o.filter)
    << "<label>results <input type=\"number\" "
       "name=\"n\" min=\"1\" max=\""
    << max_n << "\" value=\"" << o.n
    << "\"></label> <label><input type=\"checkbox\" name=\"mirror\" "
       "value=\"1\""
    << Checked(o.mirror)
    << "> also the mirror image</label> <label><input type=\"checkbox\" "
       "name=\"exclude_self\" value=\"1\""
    << Checked(o.exclude_self)
    << "> leave out this recording</label> <button>Search</button></form>\n"
    << "<div class=\"results\">\n<div class=\"query\">" << query_svg
    << "<p><b>query</b>: key-frame " << id << "</p><p>"
    << PerfLink(qp.id, qp.path) << "</p><p>frame " << q.frame << ", "
    << Fixed(q.time_s, 2) << " s, " << ExtremumKindName(q.kind)
    << "</p></div>\n";
  int rank = 0;
  for (const PoseResultView& r : results) {
    const PoseMatch& m = r.match;
    s << "<div class=\"result" << (m.far ? " far" : "") << "\">" << r.figure_svg
      << "<p><b>" << ++rank << ".</b> distance " << Fixed(m.distance, 3)
      << (m.mirrored ? " (mirrored)" : "")
      << (m.far ? " (far: nothing close)" : "") << "</p><p>"
      << PerfLink(m.performance_id, m.path)
      << "</p><p>key-frame <a href=\"/keyframes/" << m.keyframe_id
      << "/similar\">" << m.keyframe_id << "</a>, frame " << m.frame << ", "
      << Fixed(m.time_s, 2) << " s; " << m.matches
      << (m.matches == 1 ? " close key-frame" : " close key-frames")
      << "</p></div>\n";
  }
  s << "</div>\n<p class=\"facts\">" << a.searched
    << " key-frames searched (form " << PoseFormName(a.form)
    << (a.exact ? ", exact scan" : ", index")
    << "). JSON: <a "
       "href=\"/api/keyframes/"
    << id << "/similar?n=" << o.n << "&amp;mirror=" << (o.mirror ? 1 : 0)
    << "&amp;exclude_self=" << (o.exclude_self ? 1 : 0) << FilterQuery(o.filter)
    << "\">this answer</a></p>\n"
    << kTail;
  return s.str();
}

std::string PerformanceSimilarPage(const PerformanceRecord& q,
                                   const SimilarAnswer& a,
                                   const SimilarOptions& o, int max_n) {
  std::ostringstream s;
  const std::string id = std::to_string(q.id);
  s << Head("Performances like " + q.path)
    << "<h1>Other performances of this dance</h1>\n<p>like "
    << PerfLink(q.id, q.path) << ", judged by its " << a.query_keyframes
    << " key poses</p>\n";
  for (const std::string& n : a.notes)
    s << "<p class=\"note\">" << Html(n) << "</p>\n";
  s << FilterNote(a.filter, a.filter_performances) << "<form method=\"get\">"
    << FilterFields(o.filter)
    << "<label>results <input type=\"number\" "
       "name=\"n\" min=\"1\" max=\""
    << max_n << "\" value=\"" << o.n
    << "\"></label> <button>Search</button></form>\n"
    << "<table class=\"similar\">\n<thead><tr><th class=\"num\">rank</th>"
       "<th>performance</th><th class=\"num\">score</th><th "
       "class=\"num\">votes</th><th></th></tr></thead>\n<tbody>\n";
  int rank = 0;
  for (const SimilarMatch& m : a.results) {
    s << "<tr class=\"similar-performance" << (m.far ? " far" : "")
      << "\"><td class=\"num\">" << ++rank << "</td><td>"
      << PerfLink(m.performance_id, m.path) << "</td><td class=\"num\">"
      << Fixed(m.score, 3) << "</td><td class=\"num\">" << m.votes
      << "</td><td><a class=\"compare\" href=\"/compare?a=" << q.id
      << "&amp;b=" << m.performance_id << "\">compare</a>"
      << (m.far ? " (far: nothing close)" : "") << "</td></tr>\n";
  }
  s << "</tbody>\n</table>\n<p class=\"facts\">Lower scores are more alike. "
       "JSON: <a href=\"/api/performances/"
    << id << "/similar?n=" << o.n << FilterQuery(o.filter)
    << "\">this answer</a></p>\n"
    << kTail;
  return s.str();
}

std::string ComparePage(const PerformanceComparison& pc,
                        const std::string& svg) {
  const Comparison& c = pc.comparison;
  std::ostringstream s;
  const std::string a = std::to_string(pc.a.id), b = std::to_string(pc.b.id);
  s << Head("Compare " + a + " and " + b)
    << "<h1>Comparing two performances</h1>\n"
    << "<p>A: " << PerfLink(pc.a.id, pc.a.path)
    << "<br>B: " << PerfLink(pc.b.id, pc.b.path)
    << "</p>\n<p class=\"facts\">B takes " << Fixed(c.tempo_ratio, 2)
    << " s per second of A over the moving part; " << c.matched
    << " key-frames paired (" << Fixed(100 * c.matched_share, 0)
    << "%); mean pose distance along the alignment " << Fixed(c.cost, 3)
    << ". JSON: <a href=\"/api/compare?a=" << a << "&amp;b=" << b
    << "\">this comparison</a> \xC2\xB7 <a href=\"/compare?a=" << b
    << "&amp;b=" << a << "\">swap A and B</a></p>\n<div class=\"picture\">";
  const std::size_t at = svg.find("<svg");
  s << (at == std::string::npos ? svg : svg.substr(at)) << "</div>\n";
  s << "<h2>Tempo</h2>\n<table class=\"segments\"><thead><tr><th "
       "class=\"num\">A from (s)</th><th class=\"num\">A to</th><th "
       "class=\"num\">B from</th><th class=\"num\">B to</th><th "
       "class=\"num\">s of B per s of A</th></tr></thead><tbody>\n";
  for (const TempoSegment& g : c.segments)
    s << "<tr><td class=\"num\">" << Fixed(g.a_from_s, 2)
      << "</td><td class=\"num\">" << Fixed(g.a_to_s, 2)
      << "</td><td class=\"num\">" << Fixed(g.b_from_s, 2)
      << "</td><td class=\"num\">" << Fixed(g.b_to_s, 2)
      << "</td><td class=\"num\">" << Fixed(g.tempo_ratio, 2) << "</td></tr>\n";
  s << "</tbody></table>\n<h2>Key-frames of A and their partners in B</h2>\n"
    << "<table class=\"pairs\"><thead><tr><th>pair</th><th>kind</th><th "
       "class=\"num\">A key-frame</th><th class=\"num\">A time "
       "(s)</th><th class=\"num\">B key-frame</th><th class=\"num\">B "
       "time (s)</th><th class=\"num\">distance</th></tr></thead><tbody>\n";
  const auto kf = [](const CompareKeyframe& k) {
    return "<a href=\"/keyframes/" + std::to_string(k.id) + "/similar\">" +
           std::to_string(k.id) + "</a>";
  };
  for (const KeyframePair& p : c.pairs) {
    s << "<tr class=\"pair\"><td>" << Html(p.label) << "</td><td>"
      << ExtremumKindName(p.a.kind) << "</td><td class=\"num\">" << kf(p.a)
      << "</td><td class=\"num\">" << Fixed(p.a.time_s, 2)
      << "</td><td class=\"num\">" << (p.b ? kf(*p.b) : "")
      << "</td><td class=\"num\">" << (p.b ? Fixed(p.b->time_s, 2) : "")
      << "</td><td class=\"num\">" << (p.b ? Fixed(p.distance, 3) : "")
      << "</td></tr>\n";
  }
  s << "</tbody></table>\n" << kTail;
  return s.str();
}

std::string CompareFormPage(const std::vector<PerformanceRecord>& all,
                            std::int64_t a) {
  std::ostringstream s;
  s << Head("Compare") << "<h1>Compare two performances</h1>\n"
    << "<form method=\"get\" action=\"/compare\">";
  for (const char* which : {"a", "b"}) {
    s << "<p><label>" << (which[0] == 'a' ? "A" : "B") << ": <select name=\""
      << which << "\">";
    for (const PerformanceRecord& p : all)
      s << "<option value=\"" << p.id << "\""
        << (which[0] == 'a' && p.id == a ? " selected" : "") << ">" << p.id
        << "  " << Html(p.path) << "</option>";
    s << "</select></label></p>\n";
  }
  s << "<button>Compare</button></form>\n" << kTail;
  return s.str();
}

std::string ErrorPage(int http_status, const std::string& message) {
  return Head("Error " + std::to_string(http_status)) + "<h1>" +
         std::to_string(http_status) + "</h1>\n<p class=\"error\">" +
         Html(message) + "</p>\n" + kTail;
}

}  // namespace kinesphere::internal
