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
#include "serve/phrase_page.h"
#include "util/text_output.h"
#include "util/xml_text.h"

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
.no-descriptors { border-left: 4px solid #a04000; padding: 0.2em 0.8em;
                  background: #fff6ee; margin: 0.8em 0; }
form { margin: 0.8em 0; }
.picture svg { max-width: 100%; height: auto; }
td.meta { max-width: 16em; overflow: hidden; text-overflow: ellipsis;
          white-space: nowrap; }
table.archive { font-size: 0.92em; }
table.archive td.path { max-width: 30em; overflow: hidden;
                        text-overflow: ellipsis; white-space: nowrap; }
table.archive td.meta { max-width: 11em; }
dl.metadata { display: grid; grid-template-columns: max-content auto;
              gap: 0.15em 1em; margin: 0.6em 0; }
dl.metadata dt { color: #555; }
dl.metadata dd { margin: 0; }
.player { max-width: 880px; margin: 0.8em 0; }
.player .stage { position: relative; border: 1px solid #e4e4e4;
                 border-radius: 4px; background: #fcfcfc; }
.player canvas { display: block; width: 100%; height: auto; }
.player .body-view { cursor: grab; touch-action: none; }
.player .readout { position: absolute; left: 10px; top: 8px; color: #333;
                   font-variant-numeric: tabular-nums; }
.player .player-message { position: absolute; left: 10px; bottom: 4px;
                          margin: 0; }
.player .controls { display: flex; flex-wrap: wrap; align-items: center;
                    gap: 6px; margin: 6px 0; }
.player .controls .scrubber { flex: 1; min-width: 200px; }
.player .clock { font-variant-numeric: tabular-nums; min-width: 10em; }
.player .views button { margin-left: 2px; }
.player .curve { position: relative; border: 1px solid #e4e4e4;
                 border-radius: 4px; cursor: pointer; }
.player .cursor { position: absolute; top: 0; bottom: 0; width: 2px;
                  margin-left: -1px; background: #e0621b;
                  pointer-events: none; }
.player .range { position: absolute; top: 0; bottom: 0;
                 background: rgba(224, 98, 27, 0.18); pointer-events: none; }
.player .phrase-link { margin: 4px 0; }
.player-help { font-size: 0.85em; }
.picture [data-frame] { cursor: pointer; }
)";

// The archive's address from the page.
std::string Home(const PageContext& c) {
  return c.root.empty() ? "./" : c.root;
}

}  // namespace

std::string Head(const PageContext& c, const std::string& title,
                 std::string_view style) {
  return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta "
         "charset=\"utf-8\">\n<meta name=\"viewport\" "
         "content=\"width=device-width, initial-scale=1\">\n<title>" +
         Html(title) + " \xE2\x80\x94 Kinesphere</title>\n<style>" + kStyle +
         std::string(style) + "</style>\n</head>\n<body>\n<nav><a href=\"" +
         Home(c) + "\">Archive</a></nav>\n";
}

std::string PerfLink(const PageContext& c, std::int64_t id,
                     const std::string& path) {
  return "<a href=\"" + c.root + "performances/" + std::to_string(id) + "\">" +
         Html(path) + "</a>";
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
         Html(described) + " (" +
         Count(performances, "performance", "performances") + ")</p>\n";
}
// "&amp;where=..&amp;tag=.." for a link.
std::string FilterQuery(const MetadataFilter& f) {
  std::string out;
  for (const auto& [name, value] : FilterTerms(f))
    out += "&amp;" + name + "=" + UrlEncode(value);
  return out;
}

std::string Html(std::string_view s) { return EscapeXml(SanitizeText(s)); }

// A result's performer, piece and style (metadata.h NamingText) as a line
// of its own, or "" when the manifest gives none.
std::string NamesLine(const Metadata& m) {
  const std::string names = NamingText(m);
  return names.empty() ? ""
                       : "<p class=\"names\" style=\"color:#555\">" +
                             Html(names) + "</p>";
}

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

std::string RootOf(std::string_view path) {
  std::string root;
  for (std::size_t i = 1; i < path.size(); ++i)
    if (path[i] == '/') root += "../";
  return root;
}

std::string HomeOf(const PageContext& c) { return Home(c); }

namespace {

// The player's element: what player.js needs in its data- attributes, and
// what the page says without script.
std::string PlayerSection(const PageContext& c, const PerformanceSummary& sum,
                          const PlayerView& player) {
  const PerformanceRecord& p = sum.performance;
  std::ostringstream s;
  s << "<section id=\"player\" class=\"player\" data-motion=\"" << c.root
    << "api/performances/" << p.id << "/motion";
  if (player.fps > 0) s << "?fps=" << player.fps;
  s << "\" data-fps=\"" << FpsText(p.fps) << "\" data-frames=\"" << p.frames
    << "\" data-frame=\"0\" data-keyframes=\"";
  bool first = true;
  for (const KeyframeRecord& k : sum.keyframes) {
    if (!k.selected) continue;
    s << (first ? "" : " ") << k.frame << ':' << ExtremumKindName(k.kind);
    first = false;
  }
  s << "\"><p class=\"facts\">The player needs JavaScript; the key-frames "
       "are drawn below.</p></section>\n<p class=\"facts player-help\">Left "
       "limbs blue, right limbs orange, the head yellow; the shaded polygon "
       "is the floor hull S_c, the bar the height H_b. Drag "
       "the figure to turn it. Keys: space plays and pauses, \xE2\x86\x90 "
       "\xE2\x86\x92 step one frame, [ and ] go to the previous and next "
       "key-frame; a click on the curve, a marker or a figure goes there; "
       "a range dragged on the curve is a phrase to search for. "
       "Link a moment with #t=SECONDS (and &amp;play).</p>\n<script src=\""
    << c.root << "static/player.js\" defer></script>\n";
  return s.str();
}

}  // namespace

std::string PerformancePage(const PageContext& c, const PerformanceSummary& sum,
                            const Searchability& search, const std::string& svg,
                            const Figures& f, const PlayerView& player) {
  const PerformanceRecord& p = sum.performance;
  std::ostringstream s;
  const std::string id = std::to_string(p.id);
  s << Head(c, p.path) << "<h1>" << Html(p.path) << "</h1>\n<p class=\"facts\">"
    << "performance " << id << ": " << Html(p.format) << ", "
    << Count(p.frames, "frame", "frames") << " at " << FpsText(p.fps)
    << " fps (" << DurationText(p.frames, p.fps) << " s), "
    << Count(p.points, "body point", "body points") << "; unit " << Html(p.unit)
    << " (" << Html(p.unit_source) << "), up " << Html(p.up) << "; "
    << Count(p.selected_keyframes, "key-frame", "key-frames") << " selected of "
    << Count(p.keyframes, "raw volume extremum", "raw volume extrema")
    << ".</p>\n";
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
  if (!search.searchable) {
    s << "<div class=\"no-descriptors\"><p><b>"
      << (p.unreadable() ? "This take's file no longer reads."
                         : "This take cannot be searched by pose.")
      << "</b> " << Html(search.why) << "</p>";
    if (!search.detail.empty())
      s << "<p class=\"facts\">The indexer's reason: " << Html(search.detail)
        << "</p>";
    if (!p.unreadable())
      s << "<p class=\"facts\">Its volume curve and key-frames are shown "
           "below; similar poses and other performances of this dance need "
           "pose descriptors. It can be compared with another take by their "
           "volume curves.</p>";
    s << "</div>\n";
  }
  if (search.searchable && !p.unreadable() && p.fps > 0)
    s << PhraseFormSection(c, p.id, p.frames / p.fps, 0,
                           std::min(4.0, p.frames / p.fps));
  s << "<p>";
  if (search.searchable)
    s << "<a class=\"similar-performances\" href=\"" << id
      << "/similar\">Other performances of this dance</a> \xC2\xB7 ";
  if (!p.unreadable())
    s << "<a class=\"compare\" href=\"" << c.root << "compare?a=" << id
      << "\">Compare with another take"
      << (search.searchable ? "" : " (by volume)") << "</a> \xC2\xB7 ";
  s << "JSON: <a href=\"" << c.root << "api/performances/" << id
    << "\">summary</a>";
  if (svg.empty()) {  // nothing to draw (an unreadable take)
    s << "</p>\n";
  } else {
    s << " \xC2\xB7 <a href=\"" << c.root << "api/performances/" << id
      << "/svg?max=" << f.asked << "\">picture (SVG)</a></p>\n"
      << "<form method=\"get\"><label>Figures drawn (0: all, at most " << f.cap
      << "): <input type=\"number\" name=\"max\" min=\"0\" "
      << "max=\"" << f.cap << "\" value=\"" << f.asked
      << "\"></label> <button>Draw</button></form>\n";
    if (f.drawn < p.selected_keyframes && (f.asked == 0 || f.asked > f.cap))
      s << "<p class=\"note\">" << f.drawn << " of the " << p.selected_keyframes
        << " key-frames drawn: the server draws at most " << f.cap
        << " (kinesphere-query summary --svg --max 0 draws them all)</p>\n";
    if (player.shown) s << PlayerSection(c, sum, player);
    // The SVG document without its XML declaration, inline.
    const std::size_t at = svg.find("<svg");
    s << "<div class=\"picture\">\n"
      << (at == std::string::npos ? svg : svg.substr(at)) << "</div>\n";
  }
  s << "<h2>Key-frames</h2>\n<table class=\"keyframes\">\n<thead><tr><th "
       "class=\"num\">id</th><th class=\"num\">frame</th><th "
       "class=\"num\">time (s)</th><th>kind</th><th class=\"num\">volume "
       "(L)</th><th class=\"num\">floor hull (m\xC2\xB2)</th><th "
       "class=\"num\">height (m)</th><th class=\"num\">prominence "
       "(L)</th><th></th></tr></thead>\n<tbody>\n";
  for (const KeyframeRecord& k : sum.keyframes) {
    s << "<tr class=\"keyframe\"><td class=\"num\">" << k.id
      << "</td><td class=\"num\">" << k.frame
      << "</td><td class=\"num\"><a href=\"#t=" << Fixed(k.time_s, 3) << "\">"
      << Fixed(k.time_s, 3) << "</a></td><td>" << ExtremumKindName(k.kind)
      << "</td><td class=\"num\">" << Fixed(k.volume_l, 1)
      << "</td><td class=\"num\">" << Fixed(k.area_m2, 3)
      << "</td><td class=\"num\">" << Fixed(k.height_m, 3)
      << "</td><td class=\"num\">" << Fixed(k.prominence_l, 1) << "</td><td>";
    if (search.searchable && !k.descriptor.empty())
      s << "<a href=\"" << c.root << "keyframes/" << k.id
        << "/similar\">similar poses</a>";
    else if (search.searchable)
      s << "<span class=\"facts\">no pose here (markers missing)</span>";
    s << "</td></tr>\n";
  }
  s << "</tbody>\n</table>\n" << kTail;
  return s.str();
}

std::string KeyframeSimilarPage(const PageContext& c, const KeyframeRecord& q,
                                const PerformanceRecord& qp,
                                const std::string& query_svg,
                                const PoseAnswer& a,
                                const std::vector<PoseResultView>& results,
                                const PoseQueryOptions& o, int max_n) {
  std::ostringstream s;
  const std::string id = std::to_string(q.id);
  s << Head(c, "Poses like key-frame " + id) << "<h1>Poses like key-frame "
    << id << "</h1>\n";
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
    << PerfLink(c, qp.id, qp.path) << "</p><p>frame " << q.frame << ", "
    << Fixed(q.time_s, 2) << " s, " << ExtremumKindName(q.kind)
    << "</p></div>\n";
  int rank = 0;
  for (const PoseResultView& r : results) {
    const PoseMatch& m = r.match;
    // The 0.7 s either side the descriptor compares, played by
    // pose_loop.js (the figure stays still without it).
    s << "<div class=\"result" << (m.far ? " far" : "") << "\" data-motion=\""
      << c.root << "api/performances/" << m.performance_id
      << "/motion?fps=30&amp;from=" << Fixed(std::max(0.0, m.time_s - 0.7), 3)
      << "&amp;to=" << Fixed(m.time_s + 0.7, 3) << "\" data-key-frame=\""
      << m.frame << "\">" << r.figure_svg << "<p><b>" << ++rank
      << ".</b> distance " << Fixed(m.distance, 3)
      << (m.mirrored ? " (mirrored)" : "")
      << (m.far ? " (far: nothing close)" : "") << "</p><p>"
      << PerfLink(c, m.performance_id, m.path) << "</p>"
      << NamesLine(m.metadata) << "<p>key-frame <a href=\"" << c.root
      << "keyframes/" << m.keyframe_id << "/similar\">" << m.keyframe_id
      << "</a>, frame " << m.frame << ", " << Fixed(m.time_s, 2) << " s; "
      << Count(m.matches, "close key-frame", "close key-frames")
      << "</p></div>\n";
  }
  if (results.empty())
    s << "<p class=\"note\">No pose of the archive was found "
      << (a.filter.empty() ? "" : "among the performances that match ")
      << Html(a.filter) << ".</p>\n";
  s << "</div>\n<p class=\"facts\">"
    << Count(a.searched, "key-frame", "key-frames") << " searched (form "
    << PoseFormName(a.form) << (a.exact ? ", exact scan" : ", index")
    << "). JSON: <a href=\"" << c.root << "api/keyframes/" << id
    << "/similar?n=" << o.n << "&amp;mirror=" << (o.mirror ? 1 : 0)
    << "&amp;exclude_self=" << (o.exclude_self ? 1 : 0) << FilterQuery(o.filter)
    << "\">this answer</a></p>\n<script src=\"" << c.root
    << "static/pose_loop.js\" defer></script>\n"
    << kTail;
  return s.str();
}

std::string PerformanceSimilarPage(const PageContext& c, const SimilarAnswer& a,
                                   const SimilarOptions& o, int max_n) {
  std::ostringstream s;
  const std::string id = std::to_string(a.query_id);
  s << Head(c, "Performances like " + a.query_path)
    << "<h1>Other performances of this dance</h1>\n<p>like "
    << PerfLink(c, a.query_id, a.query_path) << ", judged by its "
    << Count(a.query_keyframes, "key pose", "key poses") << "</p>\n"
    << NamesLine(a.query_metadata);
  for (const std::string& n : a.notes)
    s << "<p class=\"note\">" << Html(n) << "</p>\n";
  s << FilterNote(a.filter, a.filter_performances) << "<form method=\"get\">"
    << FilterFields(o.filter)
    << "<label>results <input type=\"number\" "
       "name=\"n\" min=\"1\" max=\""
    << max_n << "\" value=\"" << o.n
    << "\"></label> <button>Search</button></form>\n"
    << "<table class=\"similar\">\n<thead><tr><th class=\"num\">rank</th>"
       "<th>performance</th>";
  // The naming columns only when some result has them.
  std::vector<const Metadata*> metas;
  for (const SimilarMatch& m : a.results) metas.push_back(&m.metadata);
  const std::vector<std::string> naming = NamingColumns(metas);
  for (const std::string& col : naming) s << "<th>" << Html(col) << "</th>";
  s << "<th class=\"num\">score</th><th "
       "class=\"num\">votes</th><th></th></tr></thead>\n<tbody>\n";
  int rank = 0;
  for (const SimilarMatch& m : a.results) {
    s << "<tr class=\"similar-performance" << (m.far ? " far" : "")
      << "\"><td class=\"num\">" << ++rank << "</td><td>"
      << PerfLink(c, m.performance_id, m.path) << "</td>";
    for (const std::string& col : naming) {
      auto it = m.metadata.find(col);
      s << "<td>" << (it == m.metadata.end() ? "" : Html(it->second))
        << "</td>";
    }
    s << "<td class=\"num\">" << Fixed(m.score, 3) << "</td><td class=\"num\">"
      << m.votes << "</td><td><a class=\"compare\" href=\"" << c.root
      << "compare?a=" << a.query_id << "&amp;b=" << m.performance_id
      << "\">compare</a>" << (m.far ? " (far: nothing close)" : "")
      << "</td></tr>\n";
  }
  s << "</tbody>\n</table>\n<p class=\"facts\">Lower scores are more alike. "
       "JSON: <a href=\""
    << c.root << "api/performances/" << id << "/similar?n=" << o.n
    << FilterQuery(o.filter) << "\">this answer</a></p>\n"
    << kTail;
  return s.str();
}

namespace {

// Both takes side by side in the player, B driven through the alignment
// (its warp: B's time per sample of A at the comparison's rate).
std::string ComparePlayerSection(const PageContext& c,
                                 const PerformanceComparison& pc,
                                 const ComparePlayerView& player) {
  const Comparison& cmp = pc.comparison;
  std::ostringstream s;
  const auto motion = [&](std::int64_t id, int fps) {
    std::string u =
        c.root + "api/performances/" + std::to_string(id) + "/motion";
    if (fps > 0) u += "?fps=" + std::to_string(fps);
    return u;
  };
  s << "<section id=\"player\" class=\"player compare\" data-motion=\""
    << motion(pc.a.id, player.fps_a) << "\" data-motion-b=\""
    << motion(pc.b.id, player.fps_b) << "\" data-fps=\"" << FpsText(pc.a.fps)
    << "\" data-frames=\"" << pc.a.frames << "\" data-fps-b=\""
    << FpsText(pc.b.fps) << "\" data-frame=\"0\" data-frame-b=\"0\" "
    << "data-keyframes=\"";
  bool first = true;
  for (const KeyframeRecord& k : pc.keyframes_a) {
    s << (first ? "" : " ") << k.frame << ':' << ExtremumKindName(k.kind);
    first = false;
  }
  s << "\" data-pairs=\"";
  first = true;
  for (const KeyframePair& p : cmp.pairs) {
    if (!p.b) continue;
    s << (first ? "" : " ") << p.a.frame << ':' << Html(p.label);
    first = false;
  }
  s << "\" data-warp-rate=\"" << FpsText(cmp.rate_hz) << "\" data-warp=\"";
  for (std::size_t k = 0; k < cmp.warp.size(); ++k)
    s << (k ? " " : "") << Fixed(cmp.warp[k], 3);
  s << "\"><p class=\"facts\">The player needs JavaScript; the pairs are "
       "drawn below.</p></section>\n<p class=\"facts player-help\">A on the "
       "left, B on the right: B's time follows A's through the alignment (or "
       "its own, with the B button); the pair passing is named above. Keys "
       "as on a performance's page.</p>\n<script src=\""
    << c.root << "static/player.js\" defer></script>\n";
  return s.str();
}

}  // namespace

std::string ComparePage(const PageContext& c, const PerformanceComparison& pc,
                        const std::string& svg,
                        const ComparePlayerView& player) {
  const Comparison& cmp = pc.comparison;
  std::ostringstream s;
  const std::string a = std::to_string(pc.a.id), b = std::to_string(pc.b.id);
  s << Head(c, "Compare " + a + " and " + b)
    << "<h1>Comparing two performances</h1>\n"
    << "<p>A: " << PerfLink(c, pc.a.id, pc.a.path)
    << "<br>B: " << PerfLink(c, pc.b.id, pc.b.path)
    << "</p>\n<p class=\"verdict\"><b>" << Html(VerdictName(cmp.verdict.kind))
    << "</b> (score " << Fixed(cmp.verdict.score, 3) << "; below "
    << Fixed(cmp.verdict.same_below, 2) << " the same movement, above "
    << Fixed(cmp.verdict.different_above, 2)
    << " different movements, calibrated on the Bandai takes)</p>\n"
    << "<p class=\"facts\">Compared by " << CompareByName(cmp.by);
  if (!cmp.by_reason.empty()) s << ": " << Html(cmp.by_reason);
  s << ". ";
  if (cmp.synced)
    s << "In sync (no warp): B's time is A's "
      << (cmp.sync_offset_s >= 0 ? "+" : "") << Fixed(cmp.sync_offset_s, 2)
      << " s (" << (cmp.sync_offset_found ? "found" : "given") << "); ";
  else
    s << "B takes " << Fixed(cmp.tempo_ratio, 2)
      << " s per second of A over the moving part; ";
  // The same comparison's other forms keep its by and sync.
  std::string how;
  if (cmp.by == CompareBy::kVolume) how += "&amp;by=volume";
  if (cmp.synced) how += "&amp;sync=1";
  s << Count(cmp.matched, "key-frame", "key-frames") << " paired ("
    << Fixed(100 * cmp.matched_share, 0) << "%); mean "
    << (cmp.by == CompareBy::kVolume ? "volume-feature" : "pose")
    << " distance along the alignment " << Fixed(cmp.cost, 3)
    << ". JSON: <a href=\"" << c.root << "api/compare?a=" << a << "&amp;b=" << b
    << how << "\">this comparison</a> \xC2\xB7 <a href=\"" << c.root
    << "compare?a=" << b << "&amp;b=" << a << how
    << "\">swap A and B</a> \xC2\xB7 <a class=\"other-b\" href=\"" << c.root
    << "compare?a=" << a << "\">A with another take</a> \xC2\xB7 <a href=\""
    << c.root << "compare?a=" << a << "&amp;b=" << b
    << (cmp.by == CompareBy::kVolume ? "" : "&amp;by=volume")
    << (cmp.synced ? "&amp;sync=1" : "") << "\">"
    << (cmp.by == CompareBy::kVolume ? "by pose (when both have poses)"
                                     : "by volume")
    << "</a> \xC2\xB7 <a href=\"" << c.root << "compare?a=" << a
    << "&amp;b=" << b << (cmp.by == CompareBy::kVolume ? "&amp;by=volume" : "")
    << (cmp.synced ? "" : "&amp;sync=1") << "\">"
    << (cmp.synced ? "with a time warp" : "in sync") << "</a></p>\n";
  if (player.shown) s << ComparePlayerSection(c, pc, player);
  s << "<div class=\"picture\">";
  const std::size_t at = svg.find("<svg");
  s << (at == std::string::npos ? svg : svg.substr(at)) << "</div>\n";
  s << "<h2>Tempo</h2>\n<table class=\"segments\"><thead><tr><th "
       "class=\"num\">A from (s)</th><th class=\"num\">A to</th><th "
       "class=\"num\">B from</th><th class=\"num\">B to</th><th "
       "class=\"num\">s of B per s of A</th></tr></thead><tbody>\n";
  for (const TempoSegment& g : cmp.segments)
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
  const auto kf = [&](const CompareKeyframe& k) {
    return "<a href=\"" + c.root + "keyframes/" + std::to_string(k.id) +
           "/similar\">" + std::to_string(k.id) + "</a>";
  };
  for (const KeyframePair& p : cmp.pairs) {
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

std::string ErrorPage(const PageContext& c, int http_status,
                      const std::string& message) {
  return Head(c, "Error " + std::to_string(http_status)) + "<h1>" +
         std::to_string(http_status) + "</h1>\n<p class=\"error\">" +
         Html(message) + "</p>\n" + kTail;
}

}  // namespace kinesphere::internal
