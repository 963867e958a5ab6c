// kinesphere-serve's phrase search pages (src/serve/phrase_page.h).
#include "serve/phrase_page.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "util/text_output.h"

namespace kinesphere::internal {
namespace {

// The picture of a curve slice: its volume as a line, the matched part
// [from_s, to_s) shaded; `w` x `h` pixels.
std::string SliceSvg(const CurveSlice& s, double from_s, double to_s) {
  constexpr double w = 360, h = 64, pad = 3;
  std::ostringstream o;
  o << "<svg class=\"phrase-curve\" xmlns=\"http://www.w3.org/2000/svg\" "
       "width=\""
    << w << "\" height=\"" << h << "\" viewBox=\"0 0 " << w << ' ' << h
    << "\" role=\"img\"><title>volume curve, " << Fixed(from_s, 2) << " to "
    << Fixed(to_s, 2) << " s shaded</title>";
  const std::size_t n = s.volume_l.size();
  if (n < 2 || s.fps <= 0) return o.str() + "</svg>";
  double lo = INFINITY, hi = -INFINITY;
  for (double v : s.volume_l)
    if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  const double t0 = s.first / s.fps, t1 = (s.first + n - 1) / s.fps;
  const auto x = [&](double t) { return (t - t0) / (t1 - t0) * w; };
  const double a = std::clamp(x(from_s), 0.0, w);
  const double b = std::clamp(x(to_s), 0.0, w);
  o << "<rect x=\"" << Fixed(a, 1) << "\" y=\"0\" width=\""
    << Fixed(std::max(1.0, b - a), 1) << "\" height=\"" << h
    << "\" fill=\"#fde3d0\"/>";
  if (!(hi >= lo)) return o.str() + "</svg>";
  const double span = hi > lo ? hi - lo : 1;
  std::string points;
  const auto flush = [&] {
    if (points.empty()) return;
    o << "<polyline fill=\"none\" stroke=\"#1f5f99\" stroke-width=\"1.5\" "
         "points=\""
      << points << "\"/>";
    points.clear();
  };
  for (std::size_t i = 0; i < n; ++i) {
    const double v = s.volume_l[i];
    if (!std::isfinite(v)) {
      flush();
      continue;
    }
    const double px = x((s.first + static_cast<double>(i)) / s.fps);
    const double py = pad + (h - 2 * pad) * (1 - (v - lo) / span);
    points += Fixed(px, 1) + "," + Fixed(py, 1) + " ";
  }
  flush();
  o << "</svg>";
  return o.str();
}

// A result's figure, inline, with when it is.
std::string Figure(const PhraseResultView& r) {
  if (r.figure_svg.empty()) return "";
  const std::size_t at = r.figure_svg.find("<svg");
  return "<div class=\"figure\">" +
         (at == std::string::npos ? r.figure_svg : r.figure_svg.substr(at)) +
         "<p class=\"facts\">the key pose at " + Fixed(r.figure_time_s, 2) +
         " s</p></div>";
}

std::string WindowUrl(const PageContext& c, std::int64_t id, bool api,
                      const PhraseAnswer& a, const PhraseOptions& o) {
  return c.root + (api ? "api/" : "") + "performances/" + std::to_string(id) +
         "/phrase?from=" + Fixed(a.from_s, 3) + "&amp;to=" + Fixed(a.to_s, 3) +
         "&amp;n=" + std::to_string(o.n) +
         (o.exclude_self ? "&amp;exclude_self=1" : "") + FilterQuery(o.filter);
}

}  // namespace

CurveSlice SliceOf(const std::vector<double>& volume_l, double fps,
                   double from_s, double to_s, double pad_s) {
  CurveSlice s;
  s.fps = fps;
  const int n = static_cast<int>(volume_l.size());
  if (n == 0 || fps <= 0) return s;
  const int a = std::clamp(
      static_cast<int>(std::floor((from_s - pad_s) * fps + 1e-6)), 0, n - 1);
  const int b = std::clamp(
      static_cast<int>(std::ceil((to_s + pad_s) * fps - 1e-6)), a, n - 1);
  s.first = a;
  s.volume_l.assign(volume_l.begin() + a, volume_l.begin() + b + 1);
  return s;
}

std::string PhraseFormSection(const PageContext& c, std::int64_t id,
                              double duration_s, double from_s, double to_s) {
  std::ostringstream s;
  s << "<form class=\"phrase\" method=\"get\" action=\"" << c.root
    << "performances/" << id
    << "/phrase\"><b>Where else is this phrase danced?</b> "
       "<label>from <input type=\"number\" name=\"from\" min=\"0\" max=\""
    << Fixed(duration_s, 2) << "\" step=\"0.1\" value=\"" << Fixed(from_s, 2)
    << "\" required></label> <label>to <input type=\"number\" name=\"to\" "
       "min=\"0\" max=\""
    << Fixed(duration_s, 2) << "\" step=\"0.1\" value=\"" << Fixed(to_s, 2)
    << "\" required></label> s <button>Find</button> <span "
       "class=\"facts\">(1 to "
    << Fixed(kPhraseMaxSeconds, 0) << " s of this take, of "
    << Fixed(duration_s, 2) << " s)</span></form>\n";
  return s.str();
}

std::string PhrasePage(const PageContext& c, std::int64_t id,
                       const std::string& path, double duration_s,
                       const PhraseAnswer* a, const PhraseOptions& o,
                       const PhraseResultView& query,
                       const std::vector<PhraseResultView>& results,
                       int max_n) {
  std::ostringstream s;
  s << Head(c, "Phrase of " + path)
    << "<h1>Where else is this phrase danced?</h1>\n<p>a phrase of "
    << PerfLink(c, id, path) << "</p>\n";
  const double from = a ? a->from_s : 0;
  const double to = a ? a->to_s : std::min(duration_s, 4.0);
  s << PhraseFormSection(c, id, duration_s, from, to);
  if (!a) return s.str() + kTail;
  for (const std::string& n : a->notes)
    s << "<p class=\"note\">" << Html(n) << "</p>\n";
  s << FilterNote(a->filter, a->filter_performances)
    << "<div class=\"query\"><p>the phrase: " << Fixed(a->rows_from_s, 2)
    << " to " << Fixed(a->rows_to_s, 2) << " s (" << a->rows
    << " poses at 10 per second), searched in " << a->searched_takes
    << " takes</p>" << Figure(query)
    << SliceSvg(query.curve, a->rows_from_s, a->rows_to_s)
    << "</div>\n<form method=\"get\"><input type=\"hidden\" name=\"from\" "
       "value=\""
    << Fixed(a->from_s, 3) << "\"><input type=\"hidden\" name=\"to\" value=\""
    << Fixed(a->to_s, 3) << "\">" << FilterFields(o.filter)
    << "<label>results <input type=\"number\" name=\"n\" min=\"1\" max=\""
    << max_n << "\" value=\"" << o.n
    << "\"></label> <label><input type=\"checkbox\" name=\"exclude_self\" "
       "value=\"1\""
    << Checked(o.exclude_self)
    << "> leave out this take</label> <button>Search</button></form>\n";
  if (results.empty()) s << "<p>No match.</p>\n";
  s << "<div class=\"results\">\n";
  int rank = 0;
  for (const PhraseResultView& r : results) {
    const PhraseMatch& m = r.match;
    s << "<div class=\"result phrase-match\"><p><b>" << ++rank << ".</b> "
      << PerfLink(c, m.performance_id, m.path) << "</p>"
      << NamesLine(m.metadata) << "<p>" << Fixed(m.from_s, 2) << " to "
      << Fixed(m.to_s, 2) << " s \xC2\xB7 score " << Fixed(m.score, 3)
      << " \xC2\xB7 tempo " << Fixed(m.tempo_ratio, 2) << "</p>";
    if (!m.same_recording.empty())
      s << "<p class=\"facts\">and " << m.same_recording.size()
        << " identical cop" << (m.same_recording.size() == 1 ? "y" : "ies")
        << "</p>";
    s << Figure(r) << SliceSvg(r.curve, m.from_s, m.to_s) << "<p><a href=\""
      << c.root << "performances/" << m.performance_id
      << "#t=" << Fixed(m.from_s, 2) << "\">play from " << Fixed(m.from_s, 2)
      << " s</a> \xC2\xB7 <a href=\"" << c.root << "performances/"
      << m.performance_id << "/phrase?from=" << Fixed(m.from_s, 2)
      << "&amp;to=" << Fixed(std::min(m.to_s, m.from_s + kPhraseMaxSeconds), 2)
      << "\">its phrase</a></p></div>\n";
  }
  s << "</div>\n<p class=\"facts\">score: the mean distance of the phrase's "
       "poses to those they are matched with in time, as they are plus "
       "each side minus its own mean posture (lower is closer); tempo: "
       "seconds of the match per second of the phrase (1.5 = danced 1.5 "
       "times slower). The shaded part of each curve is the match. JSON: "
       "<a href=\""
    << WindowUrl(c, id, true, *a, o) << "\">this answer</a></p>\n"
    << kTail;
  return s.str();
}

}  // namespace kinesphere::internal
