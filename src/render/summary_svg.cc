// RenderSummarySvg (kinesphere/summary_svg.h).
#include "kinesphere/summary_svg.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace kinesphere {
namespace {

constexpr double kWidth = 1200;
constexpr double kMarginLeft = 80;
constexpr double kMarginRight = 30;
constexpr double kPlotTop = 70;
constexpr double kPlotHeight = 320;
constexpr double kFigureHeight = 170;  // px available for the body height
constexpr double kMinCellWidth = 90;
constexpr double kCellLabelHeight = 44;
constexpr const char* kMaxColour = "#d62728";
constexpr const char* kMinColour = "#1f77b4";

std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        // Control characters are not allowed in XML 1.0.
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n') {
          out += ' ';
        } else {
          out += c;
        }
    }
  }
  return out;
}

std::string Num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", x);
  return buf;
}

// A 1-2-5 step giving about `target` intervals over `range`.
double NiceStep(double range, int target) {
  if (!(range > 0)) return 1;
  const double raw = range / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * mag;
}

std::string TickLabel(double value, double step) {
  const int decimals =
      std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals,
                std::fabs(value) < step * 1e-6 ? 0.0 : value);
  return buf;
}

const char* Colour(ExtremumKind k) {
  return k == ExtremumKind::kMax ? kMaxColour : kMinColour;
}

// Triangle pointing up (max) or down (min) centred on (x, y).
std::string Triangle(double x, double y, ExtremumKind k, double r) {
  const double d = k == ExtremumKind::kMax ? -1 : 1;  // apex direction
  return Num(x) + "," + Num(y + d * r) + " " + Num(x - r) + "," +
         Num(y - d * r * 0.6) + " " + Num(x + r) + "," + Num(y - d * r * 0.6);
}

bool Finite(const std::array<double, 3>& q) {
  return std::isfinite(q[0]) && std::isfinite(q[1]) && std::isfinite(q[2]);
}

}  // namespace

std::string RenderSummarySvg(const SummaryPicture& p) {
  std::vector<SummaryKeyframe> kfs = p.keyframes;
  std::stable_sort(kfs.begin(), kfs.end(),
                   [](const SummaryKeyframe& a, const SummaryKeyframe& b) {
                     return a.time_s < b.time_s;
                   });
  const double fps = p.fps > 0 ? p.fps : 1;
  const int n = static_cast<int>(p.volume_l.size());

  // ----- Curve ranges.
  double vlo = std::numeric_limits<double>::infinity(), vhi = -vlo;
  for (double v : p.volume_l) {
    if (std::isfinite(v)) vlo = std::min(vlo, v), vhi = std::max(vhi, v);
  }
  for (const SummaryKeyframe& k : kfs) {
    if (std::isfinite(k.volume_l)) {
      vlo = std::min(vlo, k.volume_l), vhi = std::max(vhi, k.volume_l);
    }
  }
  if (!(vhi >= vlo)) vlo = 0, vhi = 1;
  if (vhi - vlo < 1e-9) vlo -= 1, vhi += 1;
  const double ystep = NiceStep(vhi - vlo, 6);
  const double y0 = std::floor(vlo / ystep) * ystep;
  const double y1 = std::ceil(vhi / ystep) * ystep;
  double duration = n > 1 ? (n - 1) / fps : 0;
  for (const SummaryKeyframe& k : kfs) duration = std::max(duration, k.time_s);
  if (!(duration > 0)) duration = 1;
  const double xstep = NiceStep(duration, 10);
  const double x1 = std::ceil(duration / xstep - 1e-9) * xstep;

  const double plot_w = kWidth - kMarginLeft - kMarginRight;
  auto px = [&](double t) { return kMarginLeft + t / x1 * plot_w; };
  auto py = [&](double v) {
    return kPlotTop + kPlotHeight - (v - y0) / (y1 - y0) * kPlotHeight;
  };

  // ----- Figure layout: one scale for every figure.
  double fy_lo = std::numeric_limits<double>::infinity(), fy_hi = -fy_lo;
  double max_x_extent = 0;
  std::vector<double> xmids;  // the middle of each figure's x extent
  xmids.reserve(kfs.size());
  for (const SummaryKeyframe& k : kfs) {
    double xl = std::numeric_limits<double>::infinity(), xh = -xl;
    for (const auto& q : k.points) {
      if (!Finite(q)) continue;
      fy_lo = std::min(fy_lo, q[1]), fy_hi = std::max(fy_hi, q[1]);
      xl = std::min(xl, q[0]), xh = std::max(xh, q[0]);
    }
    if (xh >= xl) max_x_extent = std::max(max_x_extent, xh - xl);
    xmids.push_back(xh >= xl ? (xl + xh) / 2 : 0);
  }
  const bool any_points = fy_hi >= fy_lo;
  const double body_h = any_points ? std::max(fy_hi - fy_lo, 1e-3) : 1;
  double scale = kFigureHeight / body_h;  // px per metre
  if (max_x_extent * scale + 20 > plot_w) {
    scale = (plot_w - 20) / max_x_extent;
  }
  const double cell_w = std::max(kMinCellWidth, max_x_extent * scale + 20);
  const int per_row = std::max(1, static_cast<int>(plot_w / cell_w));
  const double cell_h = body_h * scale + kCellLabelHeight + 20;
  const int rows = static_cast<int>((kfs.size() + per_row - 1) / per_row);
  const double figures_top = kPlotTop + kPlotHeight + 80;
  const double height = figures_top + (kfs.empty() ? 40 : rows * cell_h + 30);

  std::ostringstream s;
  s << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << kWidth
    << "\" height=\"" << Num(height) << "\" viewBox=\"0 0 " << kWidth << " "
    << Num(height) << "\" font-family=\"sans-serif\" font-size=\"12\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  s << "<text class=\"title\" x=\"" << kMarginLeft
    << "\" y=\"28\" font-size=\"16\" font-weight=\"bold\">" << Escape(p.title)
    << "</text>\n";
  {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "%d frames at %.6g fps (%.2f s), %zu key-frames", n, p.fps,
                  n / fps, kfs.size());
    s << "<text x=\"" << kMarginLeft << "\" y=\"48\" fill=\"#555\">" << buf
      << "</text>\n";
  }

  // ----- Axes, grid, ticks.
  s << "<g class=\"axes\" stroke=\"#000\" stroke-width=\"1\">\n";
  for (double v = y0; v <= y1 + ystep * 1e-6; v += ystep) {
    const double y = py(v);
    s << "<line x1=\"" << kMarginLeft << "\" y1=\"" << Num(y) << "\" x2=\""
      << Num(kMarginLeft + plot_w) << "\" y2=\"" << Num(y)
      << "\" stroke=\"#e5e5e5\"/>\n"
      << "<line x1=\"" << kMarginLeft - 5 << "\" y1=\"" << Num(y) << "\" x2=\""
      << kMarginLeft << "\" y2=\"" << Num(y) << "\"/>\n"
      << "<text x=\"" << kMarginLeft - 8 << "\" y=\"" << Num(y + 4)
      << "\" text-anchor=\"end\" stroke=\"none\">" << TickLabel(v, ystep)
      << "</text>\n";
  }
  for (double t = 0; t <= x1 + xstep * 1e-6; t += xstep) {
    const double x = px(t);
    const double yb = kPlotTop + kPlotHeight;
    s << "<line x1=\"" << Num(x) << "\" y1=\"" << kPlotTop << "\" x2=\""
      << Num(x) << "\" y2=\"" << yb << "\" stroke=\"#f0f0f0\"/>\n"
      << "<line x1=\"" << Num(x) << "\" y1=\"" << yb << "\" x2=\"" << Num(x)
      << "\" y2=\"" << yb + 5 << "\"/>\n"
      << "<text x=\"" << Num(x) << "\" y=\"" << yb + 19
      << "\" text-anchor=\"middle\" stroke=\"none\">" << TickLabel(t, xstep)
      << "</text>\n";
  }
  s << "<rect x=\"" << kMarginLeft << "\" y=\"" << kPlotTop << "\" width=\""
    << Num(plot_w) << "\" height=\"" << kPlotHeight << "\" fill=\"none\"/>\n"
    << "</g>\n";
  s << "<text x=\"" << Num(kMarginLeft + plot_w / 2) << "\" y=\""
    << kPlotTop + kPlotHeight + 40
    << "\" text-anchor=\"middle\">time (s)</text>\n"
    << "<text transform=\"translate(22," << Num(kPlotTop + kPlotHeight / 2)
    << ") rotate(-90)\" text-anchor=\"middle\">volume (L)</text>\n";

  // ----- The curve, broken at NaN.
  s << "<path class=\"volume-curve\" fill=\"none\" stroke=\"#333\" "
       "stroke-width=\"1.3\" stroke-linejoin=\"round\" d=\"";
  bool pen_down = false;
  for (int i = 0; i < n; ++i) {
    const double v = p.volume_l[i];
    if (!std::isfinite(v)) {
      pen_down = false;
      continue;
    }
    s << (pen_down ? "L" : "M") << Num(px(i / fps)) << " " << Num(py(v)) << " ";
    pen_down = true;
  }
  s << "\"/>\n";

  // ----- Markers, numbered; numbers thinned where crowded.
  double last_label_x = -1e9;
  for (size_t i = 0; i < kfs.size(); ++i) {
    const SummaryKeyframe& k = kfs[i];
    const bool is_max = k.kind == ExtremumKind::kMax;
    const double x = px(k.time_s);
    const double y =
        std::isfinite(k.volume_l) ? py(k.volume_l) : kPlotTop + kPlotHeight;
    s << "<polygon class=\"kf-marker " << (is_max ? "max" : "min")
      << "\" points=\"" << Triangle(x, y + (is_max ? -7 : 7), k.kind, 6)
      << "\" fill=\"" << Colour(k.kind) << "\"><title>#" << i + 1 << " "
      << ExtremumKindName(k.kind) << " t=" << Num(k.time_s) << " s, "
      << Num(k.volume_l) << " L</title></polygon>\n";
    const std::string label = std::to_string(i + 1);
    // Below a minimum, above a maximum; a minimum at the bottom of the plot
    // is labelled above itself so as not to hit the axis labels.
    double label_y = is_max ? y - 17 : y + 26;
    if (label_y > kPlotTop + kPlotHeight - 3) label_y = y - 3;
    if (x - last_label_x >= 8.0 * label.size() + 6) {
      s << "<text class=\"kf-label\" x=\"" << Num(x) << "\" y=\""
        << Num(label_y) << "\" text-anchor=\"middle\" "
        << "font-size=\"10\" stroke=\"white\" stroke-width=\"3\" "
           "paint-order=\"stroke\" fill=\""
        << Colour(k.kind) << "\">" << label << "</text>\n";
      last_label_x = x;
    }
  }

  // ----- Legend (top right, above the plot).
  {
    const double lx = kMarginLeft + plot_w - 260, ly = 44;
    s << "<g class=\"legend\">\n"
      << "<polygon points=\"" << Triangle(lx, ly - 4, ExtremumKind::kMax, 6)
      << "\" fill=\"" << kMaxColour << "\"/>\n"
      << "<text x=\"" << lx + 12 << "\" y=\"" << ly
      << "\">maximum of volume</text>\n"
      << "<polygon points=\""
      << Triangle(lx + 140, ly - 4, ExtremumKind::kMin, 6) << "\" fill=\""
      << kMinColour << "\"/>\n"
      << "<text x=\"" << lx + 152 << "\" y=\"" << ly
      << "\">minimum of volume</text>\n</g>\n";
  }

  // ----- Figures.
  if (!kfs.empty()) {
    s << "<text x=\"" << kMarginLeft << "\" y=\"" << Num(figures_top - 18)
      << "\" font-weight=\"bold\">Key-frames, seen from the front (same "
         "scale; bar = 1 m)</text>\n";
    // A 1 m scale bar.
    const double bx = kMarginLeft + 420, by = figures_top - 22;
    s << "<line x1=\"" << Num(bx) << "\" y1=\"" << Num(by) << "\" x2=\""
      << Num(bx + std::min(scale, plot_w - 420)) << "\" y2=\"" << Num(by)
      << "\" stroke=\"#000\" stroke-width=\"2\"/>\n";
  }
  for (size_t i = 0; i < kfs.size(); ++i) {
    const SummaryKeyframe& k = kfs[i];
    const int row = static_cast<int>(i) / per_row;
    const int col = static_cast<int>(i) % per_row;
    const double cx = kMarginLeft + (col + 0.5) * cell_w;
    const double top = figures_top + row * cell_h;
    const double ground = top + 10 + body_h * scale;
    const double xmid = xmids[i];
    auto fx = [&](double x) { return cx + (x - xmid) * scale; };
    auto fy = [&](double y) { return ground - (y - fy_lo) * scale; };
    const char* colour = Colour(k.kind);
    s << "<g class=\"figure " << ExtremumKindName(k.kind) << "\">\n"
      << "<line x1=\"" << Num(cx - cell_w / 2 + 8) << "\" y1=\"" << Num(ground)
      << "\" x2=\"" << Num(cx + cell_w / 2 - 8) << "\" y2=\"" << Num(ground)
      << "\" stroke=\"#bbb\"/>\n"
      << "<g stroke=\"" << colour
      << "\" stroke-width=\"2\" stroke-linecap=\"round\">\n";
    const int np = static_cast<int>(k.points.size());
    for (const auto& e : k.edges) {
      if (e.first < 0 || e.second < 0 || e.first >= np || e.second >= np) {
        continue;
      }
      const auto& a = k.points[e.first];
      const auto& b = k.points[e.second];
      if (!Finite(a) || !Finite(b)) continue;
      s << "<line x1=\"" << Num(fx(a[0])) << "\" y1=\"" << Num(fy(a[1]))
        << "\" x2=\"" << Num(fx(b[0])) << "\" y2=\"" << Num(fy(b[1]))
        << "\"/>\n";
    }
    s << "</g>\n";
    if (k.edges.empty()) {  // marker data: dots
      for (const auto& q : k.points) {
        if (!Finite(q)) continue;
        s << "<circle cx=\"" << Num(fx(q[0])) << "\" cy=\"" << Num(fy(q[1]))
          << "\" r=\"1.8\" fill=\"" << colour << "\"/>\n";
      }
    }
    char buf[96];
    std::snprintf(buf, sizeof buf, "#%zu  %.2f s", i + 1, k.time_s);
    s << "<text x=\"" << Num(cx) << "\" y=\"" << Num(ground + 16)
      << "\" text-anchor=\"middle\">" << buf << "</text>\n";
    std::snprintf(buf, sizeof buf, "%s, %.0f L",
                  ExtremumKindName(k.kind).data(), k.volume_l);
    s << "<text x=\"" << Num(cx) << "\" y=\"" << Num(ground + 30)
      << "\" text-anchor=\"middle\" font-size=\"11\" fill=\"" << colour << "\">"
      << buf << "</text>\n";
    s << "</g>\n";
  }
  s << "</svg>\n";
  return s.str();
}

}  // namespace kinesphere
