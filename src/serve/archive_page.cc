// The archive page and the compare form (serve/pages.h): the archive
// browsed like a library (facets, chips, thumbnails) and the choice of two
// takes to compare.
#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "kinesphere/metadata.h"
#include "serve/pages.h"
#include "util/text_output.h"
#include "util/text_util.h"

namespace kinesphere::internal {
namespace {

// Fits 1400 px: the facets in a column of 12.5em, the table in the rest
// (its path and metadata cells cut with an ellipsis, whole on hover).
constexpr const char* kArchiveStyle = R"(
.library { display: flex; align-items: flex-start; gap: 0.8em; }
.facets { flex: 0 0 12.5em; font-size: 0.88em; }
.facets h2 { font-size: 1em; margin: 0.3em 0; }
.facet h3 { font-size: 0.95em; margin: 0.9em 0 0.2em; color: #555;
            text-transform: capitalize; }
.facet ul { list-style: none; margin: 0; padding: 0; }
.facet li { display: flex; justify-content: space-between; gap: 0.5em;
            padding: 1px 0; }
.facet li a { overflow: hidden; text-overflow: ellipsis; white-space: nowrap;
              text-decoration: none; }
.facet li a:hover { text-decoration: underline; }
.facet li.active a { font-weight: bold; color: #222; }
.facet .count { color: #777; font-variant-numeric: tabular-nums; }
.facet details summary { color: #555; cursor: pointer; margin: 2px 0; }
.listing { flex: 1 1 auto; min-width: 0; }
.chips { margin: 0.5em 0; display: flex; flex-wrap: wrap; gap: 6px;
         align-items: center; }
.chip { display: inline-block; border: 1px solid #b9cbe0; background: #eef4fb;
        border-radius: 12px; padding: 1px 10px; color: #1d3f66;
        text-decoration: none; font-size: 0.9em; }
.chip:hover { background: #dce9f7; }
.chip .x { margin-left: 6px; color: #777; }
table.archive { width: 100%; font-size: 0.88em; }
table.archive th, table.archive td { padding: 0.2em 0.35em; }
table.archive th { vertical-align: bottom; }
table.archive td { vertical-align: middle; }
table.archive td.thumb { padding: 1px 4px; white-space: nowrap; }
table.archive td.thumb a { display: inline-block; vertical-align: middle; }
svg.spark { display: inline-block; vertical-align: middle; }
svg.spark .band { fill: #c9d9ec; stroke: #4a78a8; stroke-width: 0.8; }
svg.spark .pose-at { stroke: #d62728; stroke-width: 1.2; }
table.archive td.path { max-width: 14em; }
table.archive td.path .facts { font-size: 0.85em; }
table.archive td.path a, table.archive td.path .facts { display: block;
  overflow: hidden; text-overflow: ellipsis; white-space: nowrap; }
table.archive td.meta { max-width: 7em; }
table.archive td.meta a { color: inherit; text-decoration: none; }
table.archive td.meta a:hover { text-decoration: underline; }
table.archive .tag { display: inline-block; background: #f0f0f0;
                     border-radius: 3px; padding: 0 4px; margin: 1px 2px 1px 0;
                     font-size: 0.9em; }
)";

// An archive view as its address's query: the view's terms with one added
// or removed, the page given or not.
struct ViewQuery {
  std::string text, sort;
  bool desc = false;
  std::vector<std::pair<std::string, std::string>> terms;  // where/tag
  int page = 0;                                            // 0: none

  explicit ViewQuery(const ArchiveView& v)
      : text(v.text), sort(v.sort), desc(v.descending) {
    for (const MetadataFilter::Condition& c : v.filter.where)
      terms.emplace_back("where", c.Text());
    for (const std::string& t : v.filter.tags) terms.emplace_back("tag", t);
  }
  // "?sort=..&amp;desc=1&amp;q=..&amp;where=..&amp;tag=..&amp;page=N".
  std::string Href(const PageContext& c) const {
    std::string out = HomeOf(c) + "?sort=" + UrlEncode(sort);
    if (desc) out += "&amp;desc=1";
    if (!text.empty()) out += "&amp;q=" + UrlEncode(text);
    for (const auto& [name, value] : terms)
      out += "&amp;" + name + "=" + UrlEncode(value);
    if (page > 0) out += "&amp;page=" + std::to_string(page);
    return out;
  }
  bool Has(const std::string& name, const std::string& value) const {
    return std::find(terms.begin(), terms.end(), std::pair(name, value)) !=
           terms.end();
  }
  ViewQuery With(const std::string& name, const std::string& value) const {
    ViewQuery q = *this;
    if (!Has(name, value)) q.terms.emplace_back(name, value);
    return q;
  }
  ViewQuery Without(std::size_t term) const {
    ViewQuery q = *this;
    q.terms.erase(q.terms.begin() + static_cast<std::ptrdiff_t>(term));
    return q;
  }
};

// The term a facet's value adds: tag=TAG for tags, else where=KEY=VALUE.
std::pair<std::string, std::string> TermOf(const std::string& key,
                                           const std::string& value) {
  if (key == "tags") return {"tag", value};
  return {"where", key + "=" + value};
}

// The filter as chips, each a link to the view without it.
void WriteChips(std::ostringstream& s, const PageContext& c,
                const ArchiveView& v) {
  const ViewQuery q(v);
  if (q.terms.empty() && v.text.empty()) return;
  s << "<div class=\"chips\"><span class=\"facts\">Showing only:</span>";
  const auto chip = [&](const std::string& href, const std::string& label) {
    s << "<a class=\"chip\" href=\"" << href << "\" title=\"remove this "
      << "filter\">" << Html(label)
      << "<span class=\"x\" aria-label=\"remove\">\xC3\x97</span></a>";
  };
  for (std::size_t i = 0; i < q.terms.size(); ++i) {
    const auto& [name, value] = q.terms[i];
    std::string label = value;
    if (name == "tag") {
      label = "tag " + value;
    } else if (const std::size_t at = value.find_first_of("=~");
               at != std::string::npos) {
      label = value.substr(0, at) + (value[at] == '=' ? " = " : " contains ") +
              value.substr(at + 1);
    }
    chip(q.Without(i).Href(c), label);
  }
  if (!v.text.empty()) {
    ViewQuery without = q;
    without.text.clear();
    chip(without.Href(c), "\xE2\x80\x9C" + v.text + "\xE2\x80\x9D");
  }
  s << "<a href=\"" << HomeOf(c) << "\">show all</a></div>\n";
}

void WriteFacetValue(std::ostringstream& s, const PageContext& c,
                     const ViewQuery& q, const std::string& key,
                     const FacetValue& fv) {
  const auto [name, value] = TermOf(key, fv.value);
  std::string href;
  if (fv.active) {  // its link removes it
    for (std::size_t i = 0; i < q.terms.size(); ++i)
      if (q.terms[i].first == name &&
          EqualsIgnoreCase(q.terms[i].second, value))
        href = q.Without(i).Href(c);
  }
  if (href.empty()) href = q.With(name, value).Href(c);
  s << "<li" << (fv.active ? " class=\"active\"" : "") << "><a href=\"" << href
    << "\" title=\"" << Html(fv.value)
    << (fv.active ? " (click to remove)" : "") << "\">" << Html(fv.value)
    << "</a><span class=\"count\">" << fv.count << "</span></li>";
}

// Each facet: its first values, the rest behind a <details>.
void WriteFacets(std::ostringstream& s, const PageContext& c,
                 const ArchiveRows& a, const ArchiveView& v) {
  if (a.facets.empty()) return;
  constexpr std::size_t kShown = 8;
  const ViewQuery q(v);
  s << "<aside class=\"facets\"><h2>Browse by</h2>\n";
  for (const Facet& f : a.facets) {
    s << "<section class=\"facet\" data-key=\"" << Html(f.key) << "\"><h3>"
      << Html(f.key == "tags" ? "tags" : f.key) << "</h3><ul>";
    for (std::size_t i = 0; i < f.values.size() && i < kShown; ++i)
      WriteFacetValue(s, c, q, f.key, f.values[i]);
    s << "</ul>";
    if (f.values.size() > kShown) {
      s << "<details><summary>" << f.values.size() - kShown
        << " more</summary><ul>";
      for (std::size_t i = kShown; i < f.values.size(); ++i)
        WriteFacetValue(s, c, q, f.key, f.values[i]);
      s << "</ul></details>";
    }
    if (f.more > 0)
      s << "<p class=\"facts\">and " << f.more
        << " more: search for them above</p>";
    s << "</section>\n";
  }
  s << "</aside>\n";
}

// The volume curve as a band (each span's least to greatest), on the
// take's own range, the key pose's moment marked.
std::string Sparkline(const ArchiveThumb& t, const PerformanceRecord& p) {
  constexpr double kW = 100, kH = 30, kPad = 2;
  const std::size_t n = t.lo.size();
  float lo = 0, hi = 0;
  bool any = false;
  for (std::size_t i = 0; i < n; ++i)
    if (std::isfinite(t.lo[i])) {
      lo = any ? std::min(lo, t.lo[i]) : t.lo[i];
      hi = any ? std::max(hi, t.hi[i]) : t.hi[i];
      any = true;
    }
  std::ostringstream s;
  s << "<svg class=\"spark\" width=\"" << kW << "\" height=\"" << kH
    << "\" viewBox=\"0 0 " << kW << " " << kH << "\" role=\"img\"><title>";
  if (!any) {
    s << "no volume curve stored</title></svg>";
    return s.str();
  }
  s << "volume " << Fixed(lo, 0) << "\xE2\x80\x93" << Fixed(hi, 0) << " L over "
    << DurationText(p.frames, p.fps) << " s";
  if (!t.pose_svg.empty())
    s << "; the key pose at " << Fixed(t.pose_time_s, 1) << " s";
  s << "</title>";
  const double range = std::max(static_cast<double>(hi - lo), 1e-6);
  const auto x = [&](std::size_t i) {
    return n < 2 ? kW / 2 : kPad + (kW - 2 * kPad) * i / (n - 1);
  };
  const auto y = [&](float v) {
    return kH - kPad - (kH - 2 * kPad) * (v - lo) / range;
  };
  // One closed band per run of spans with a volume (whole pixels: a
  // sparkline needs no finer).
  for (std::size_t i = 0; i < n;) {
    if (!std::isfinite(t.lo[i])) {
      ++i;
      continue;
    }
    std::size_t end = i;
    while (end < n && std::isfinite(t.lo[end])) ++end;
    s << "<path class=\"band\" d=\"M";
    for (std::size_t k = i; k < end; ++k)
      s << Fixed(x(k), 0) << ',' << Fixed(y(t.hi[k]), 0) << ' ';
    for (std::size_t k = end; k-- > i;)
      s << Fixed(x(k), 0) << ',' << Fixed(y(t.lo[k]) + 0.6, 0) << ' ';
    s << "Z\"/>";
    i = end;
  }
  if (!t.pose_svg.empty() && p.frames > 1) {
    const double px = kPad + (kW - 2 * kPad) * t.pose_frame /
                                 static_cast<double>(p.frames - 1);
    s << "<line class=\"pose-at\" x1=\"" << Fixed(px, 1) << "\" x2=\""
      << Fixed(px, 1) << "\" y1=\"0\" y2=\"" << kH << "\"/>";
  }
  s << "</svg>";
  return s.str();
}

// A metadata cell: its value a link that filters on it (each tag its own).
std::string MetaCell(const PageContext& c, const ViewQuery& q,
                     const std::string& key, const std::string& value) {
  std::string out;
  if (key == "tags") {
    for (const std::string& t : SplitTags(value))
      out += "<a class=\"tag\" href=\"" + q.With("tag", t).Href(c) +
             "\" title=\"only tag " + Html(t) + "\">" + Html(t) + "</a>";
    return out;
  }
  const auto [name, term] = TermOf(key, value);
  return "<a href=\"" + q.With(name, term).Href(c) + "\" title=\"only " +
         Html(key) + " " + Html(value) + "\">" + Html(value) + "</a>";
}

void WriteRow(std::ostringstream& s, const PageContext& c, const ArchiveRows& a,
              const ViewQuery& q, std::size_t i) {
  const PerformanceRecord& p = a.rows[i];
  const std::string page = c.root + "performances/" + std::to_string(p.id);
  s << "<tr class=\"performance\" data-id=\"" << p.id << "\">";
  if (!a.thumbs.empty()) {
    const ArchiveThumb& t = a.thumbs[i];
    const std::string at =
        t.pose_svg.empty() ? "" : "#t=" + Fixed(t.pose_time_s, 2);
    s << "<td class=\"thumb\"><a href=\"" << page << at
      << "\" title=\"play from the key pose\">" << Sparkline(t, p) << "</a>";
    if (!t.pose_svg.empty()) {
      const std::size_t svg = t.pose_svg.find("<svg");
      s << "<a href=\"" << page << at << "\">"
        << (svg == std::string::npos ? t.pose_svg : t.pose_svg.substr(svg))
        << "</a>";
    }
    s << "</td>";
  }
  // The file's name, under it its folder after the archive's, the whole
  // path on hover.
  const std::size_t cut =
      a.common_root.size() > 1 && p.path.size() > a.common_root.size()
          ? a.common_root.size()
          : 0;
  const std::string relative = p.path.substr(cut);
  const std::size_t slash = relative.rfind('/');
  const std::string folder =
      slash == std::string::npos ? "" : relative.substr(0, slash + 1);
  s << "<td class=\"num\">" << p.id << "</td><td class=\"path\" title=\""
    << Html(p.path) << "\"><a href=\"" << page << "\">"
    << Html(relative.substr(folder.size())) << "</a><span class=\"facts\">"
    << (folder.empty() ? "" : Html(folder) + " \xC2\xB7 ") << Html(p.format)
    << " \xC2\xB7 " << FpsText(p.fps) << " fps \xC2\xB7 "
    << Count(p.frames, "frame", "frames")
    << (p.unreadable() ? " \xC2\xB7 file no longer reads" : "")
    << "</span></td>";
  for (const std::string& key : a.columns) {
    auto it = p.metadata.find(key);
    s << "<td class=\"meta\"";
    if (it != p.metadata.end())
      s << " title=\"" << Html(it->second) << "\">"
        << (Filterable(key) ? MetaCell(c, q, key, it->second)
                            : Html(it->second));
    else
      s << ">";
    s << "</td>";
  }
  s << "<td class=\"num\">" << DurationText(p.frames, p.fps)
    << "</td><td class=\"num\">" << p.selected_keyframes << "</td></tr>\n";
}

void WriteTable(std::ostringstream& s, const PageContext& c,
                const ArchiveRows& a, const ArchiveView& v) {
  const ViewQuery q(v);
  // A column's link sorts by it, ascending, or descending when it is
  // already the ascending sort; the view's filter kept.
  const auto header = [&](const std::string& key, const std::string& label,
                          bool num) {
    ViewQuery by = q;
    by.sort = key;
    by.desc = v.sort == key && !v.descending;
    std::string arrow;
    if (v.sort == key) arrow = v.descending ? " \xE2\x96\xBC" : " \xE2\x96\xB2";
    return std::string("<th") + (num ? " class=\"num\"" : "") + "><a href=\"" +
           by.Href(c) + "\">" + Html(label) + arrow + "</a></th>";
  };
  s << "<table class=\"archive\">\n<thead><tr>";
  if (!a.thumbs.empty())
    s << "<th title=\"the volume curve, and the key pose (its moment marked "
         "red on the curve)\">volume, key pose</th>";
  s << header("id", "id", true) << header("path", "take", false);
  for (const std::string& key : a.columns)
    s << header("meta." + key, key, false);
  s << header("duration", "seconds", true)
    << header("keyframes", "key-frames", true) << "</tr></thead>\n<tbody>\n";
  for (std::size_t i = 0; i < a.rows.size(); ++i) WriteRow(s, c, a, q, i);
  s << "</tbody>\n</table>\n";
}

void WritePages(std::ostringstream& s, const PageContext& c,
                const ArchiveRows& a, const ArchiveView& v) {
  if (a.pages <= 1) return;
  ViewQuery q(v);
  s << "<p class=\"pages\">";
  if (a.page > 1) {
    q.page = a.page - 1;
    s << "<a rel=\"prev\" href=\"" << q.Href(c) << "\">\xE2\x80\xB9 previous "
      << kArchivePageRows << "</a> ";
  }
  s << "page " << a.page << " of " << a.pages;
  if (a.page < a.pages) {
    q.page = a.page + 1;
    s << " <a rel=\"next\" href=\"" << q.Href(c) << "\">next "
      << kArchivePageRows << " \xE2\x80\xBA</a>";
  }
  s << "</p>\n";
}

}  // namespace

std::string ArchivePage(const PageContext& c, const std::string& db_name,
                        const ArchiveRows& a, const ArchiveView& v) {
  std::ostringstream s;
  const bool narrowed = !v.text.empty() || !v.filter.empty();
  s << Head(c, "Archive", kArchiveStyle) << "<h1>Archive " << Html(db_name)
    << "</h1>\n<p class=\"facts\">"
    << Count(static_cast<long long>(a.total), "performance", "performances");
  if (narrowed) s << ", " << a.matching << " matching";
  if (a.pages > 1)
    s << "; rows " << a.first + 1 << "\xE2\x80\x93" << a.first + a.rows.size()
      << " (page " << a.page << " of " << a.pages << ")";
  if (!a.common_root.empty() && a.common_root != "/")
    s << "; paths below are in <span class=\"root\">" << Html(a.common_root)
      << "</span>";
  s << ".</p>\n";
  // The form keeps the sort and the where/tag terms of the view.
  s << "<form method=\"get\" action=\"" << HomeOf(c)
    << "\"><label>Search path, format and metadata: <input "
       "type=\"search\" name=\"q\" maxlength=\""
    << kMaxArchiveText << "\" value=\"" << Html(v.text)
    << "\"></label> <input type=\"hidden\" name=\"sort\" value=\""
    << Html(v.sort) << "\">";
  for (const auto& [name, value] : ViewQuery(v).terms)
    s << "<input type=\"hidden\" name=\"" << name << "\" value=\""
      << Html(value) << "\">";
  s << "<button>Search</button></form>\n";
  WriteChips(s, c, v);
  s << "<div class=\"library\">\n";
  WriteFacets(s, c, a, v);
  s << "<div class=\"listing\">\n";
  WriteTable(s, c, a, v);
  WritePages(s, c, a, v);
  if (a.rows.empty())
    s << "<p class=\"note\">"
      << (a.total == 0 ? "The catalog holds no performances yet: index some "
                         "with kinesphere-index."
                       : "No performance matches this filter.")
      << "</p>\n";
  s << "<p class=\"facts\">JSON: <a href=\"" << c.root << "api/performances";
  std::string terms;
  for (const auto& [name, value] : ViewQuery(v).terms)
    terms += (terms.empty() ? "?" : "&amp;") + name + "=" + UrlEncode(value);
  s << terms << "\">the list</a>"
    << (v.text.empty() ? ""
                       : " (without the search text, which it does not take)")
    << "</p>\n</div>\n</div>\n"
    << kTail;
  return s.str();
}

namespace {

// "12  noh/a.bvh — Hagoromo · Kanze · Noh" (the path after `root`).
std::string PickLabel(const PerformanceRecord& p, const std::string& root) {
  std::string label = std::to_string(p.id) + "  " +
                      (root.size() > 1 && p.path.size() > root.size()
                           ? p.path.substr(root.size())
                           : p.path);
  std::string about;
  for (const char* key : {"piece", "performer", "style"})
    if (auto it = p.metadata.find(key); it != p.metadata.end())
      about += (about.empty() ? "" : " \xC2\xB7 ") + it->second;
  if (!about.empty()) label += " \xE2\x80\x94 " + about;
  if (p.descriptor_note) label += "  (no pose descriptors: by volume)";
  return label;
}

void WritePicker(std::ostringstream& s, const char* name, const char* label,
                 const std::vector<PickGroup>& groups, std::int64_t selected,
                 const std::string& root) {
  std::size_t total = 0;
  for (const PickGroup& g : groups) total += g.takes.size();
  s << "<p class=\"picker\"><label for=\"pick-" << name << "\">" << label
    << ":</label> <input type=\"search\" class=\"pick-filter\" data-for=\"pick-"
    << name << "\" placeholder=\"type to filter: path, piece, performer, "
    << "style\" size=\"40\" hidden> <select name=\"" << name << "\" id=\"pick-"
    << name << "\" required><option value=\"\"" << (selected ? "" : " selected")
    << ">choose a take (" << total << ")</option>";
  for (const PickGroup& g : groups) {
    const bool grouped = groups.size() > 1;
    if (grouped) s << "<optgroup label=\"" << Html(g.label) << "\">";
    for (const PerformanceRecord* p : g.takes)
      s << "<option value=\"" << p->id << "\""
        << (p->id == selected ? " selected" : "") << ">"
        << Html(PickLabel(*p, root)) << "</option>";
    if (grouped) s << "</optgroup>";
  }
  s << "</select></p>\n";
}

}  // namespace

std::string CompareFormPage(const PageContext& c,
                            const std::vector<PerformanceRecord>& comparable,
                            std::int64_t a) {
  std::ostringstream s;
  s << Head(c, "Compare") << "<h1>Compare two performances</h1>\n";
  if (comparable.size() < 2) {
    s << "<p class=\"note\">The archive has "
      << (comparable.empty() ? "no take" : "only one take")
      << " that can be compared.</p>\n"
      << kTail;
    return s.str();
  }
  const std::string root = CommonFolder(comparable);
  const ComparePick all = PickFor(comparable, 0);
  const ComparePick b = PickFor(comparable, a);
  s << "<form method=\"get\" action=\"" << c.root << "compare\">";
  WritePicker(s, "a", "A", all.groups, a, root);
  WritePicker(s, "b", "B", b.groups, b.preset_b, root);
  if (a != 0 && b.preset_b == 0)
    s << "<p class=\"facts\">No other take of the same piece: choose B "
         "(takes of the same performer and style come first).</p>\n";
  s << "<p><label>By: <select name=\"by\"><option value=\"auto\" "
       "selected>pose when both have pose descriptors, else volume</option>"
       "<option value=\"pose\">pose</option><option value=\"volume\">the "
       "volume curves only</option></select></label> <label><input "
       "type=\"checkbox\" name=\"sync\" value=\"1\"> in sync (recorded "
       "together: no time warp)</label></p>\n"
    << "<button>Compare</button></form>\n<script src=\"" << c.root
    << "static/picker.js\" defer></script>\n"
    << kTail;
  return s.str();
}

}  // namespace kinesphere::internal
