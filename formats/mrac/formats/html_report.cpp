#include "mrac/formats/html_report.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>

#include "mrac/formats/atomic_file.hpp"
#include "mrac/formats/page_record.hpp"
#include "mrac/formats/robot_snapshots.hpp"
#include "mrac/formats/robot_viewer.hpp"
#include "mrac/formats/svg_common.hpp"

namespace mrac::formats {

namespace {

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

// `x` as a stream writes it with std::fixed and precision `prec` (printf's %.*f: std::to_chars gives
// the same characters, without a stream per number).
std::string num(double x, int prec = 3) {
  char b[400];
  return std::string(b, std::to_chars(b, b + sizeof b, x, std::chars_format::fixed, std::clamp(prec, 0, 17)).ptr);
}

// One column of a Table (or a whole vector) seen in place: the plots read the clip's tables without
// copying them (issue 18: the page's memory does not grow with the clip).
struct Col {
  const double* p = nullptr;
  size_t stride = 1, n = 0;
  Col() = default;
  Col(const double* data, size_t s, size_t count) : p(data), stride(s), n(count) {}
  Col(const std::vector<double>& v) : p(v.data()), n(v.size()) {}  // NOLINT: a view of a vector that outlives it
  Col(std::vector<double>&&) = delete;  // never of a temporary
  double operator[](size_t i) const { return p[i * stride]; }
  size_t size() const { return n; }
  bool empty() const { return n == 0; }
  double front() const { return (*this)[0]; }
  double back() const { return (*this)[n - 1]; }
};

struct Series {
  std::string name, color;
  Col x, y;
  bool dashed = false;
};

// "Nice" tick step for a range.
double tickStep(double range) {
  const double raw = range / 5.0;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * mag;
}

// What a plot draws besides its series: bands of y over x (a filled band, or its two bounds as dashed
// lines), shaded x intervals and labelled vertical lines (times on the time plots).
// A band is the extent along `axis` (0 x, 1 y) of a per-step polygon (x0, y0, x1, y1, ..., `count`
// vertices per row), computed where it is drawn; no polygon (flight): NaN.
struct Band {
  std::string name, cls;  // cls "support": filled; "shrunk": the two bounds dashed
  Col x;
  const RunTable* poly = nullptr;
  const Table* count = nullptr;
  int axis = 0;
  size_t size() const { return x.size(); }
  // The band at step i: false (no band) when not finite.
  bool at(size_t i, double& lo, double& hi) const {
    lo = INFINITY, hi = -INFINITY;
    const int row = static_cast<int>(i);
    if (row < poly->rows() && row < count->rows()) {
      const int k = std::clamp(static_cast<int>((*count)(row, 0)), 0, poly->cols / 2);
      for (int v = 0; v < k; ++v) {
        const double c = (*poly)(row, 2 * v + axis);
        lo = std::min(lo, c), hi = std::max(hi, c);
      }
    }
    return std::isfinite(x[i]) && std::isfinite(lo) && std::isfinite(hi);
  }
};
struct Shade {
  double x0, x1;
  std::string label, cls;
};
struct VLine {
  double x;
  std::string label, cls;
};
struct Marks {
  std::vector<Band> bands;
  std::vector<Shade> shades;  // clipped to the data's range
  std::vector<VLine> lines;  // always shown: the range grows to them
};

// The points a plot draws of a series of n samples. Up to kAllPoints samples, every one. Longer
// series are decimated to a bound independent of their length: the samples fall into kColumns
// buckets (the plot's pixel columns when x grows with i, as on the time plots, else consecutive
// runs of indices), and each bucket keeps its first and last sample and those of its smallest and
// largest values (of y, and of x when x does not grow): the peaks stay, at most 6 kColumns points.
// `valid(i)` false is a gap: with `split`, it ends a run (a bucket holding a gap keeps nothing,
// so the runs are at most kColumns too); without, the sample is skipped.
constexpr size_t kAllPoints = 3000;
constexpr int kColumns = 560;  // the plot area's width in pixels (W − L − R)
constexpr long kSameBucket = -2;  // a bucket() answer: the sample stays in the current bucket

template <typename Bucket, typename Valid, typename Y, typename X>
std::vector<std::vector<size_t>> decimate(size_t n, Bucket&& bucket, Valid&& valid, Y&& y, X&& x, bool use_x,
                                          bool split) {
  std::vector<std::vector<size_t>> runs(1);
  if (n < kAllPoints) {
    for (size_t i = 0; i < n; ++i) {
      if (valid(i))
        runs.back().push_back(i);
      else if (split && !runs.back().empty())
        runs.emplace_back();
    }
    return runs;
  }
  long current = -1;
  bool gap = false;
  size_t pick[6];
  int picks = 0;
  size_t first = 0, last = 0, ylo = 0, yhi = 0, xlo = 0, xhi = 0;
  // The bucket's points (sorted, each once) appended to the current run; a gap in it ends the run.
  auto flush = [&] {
    if (picks > 0) {
      picks = 0;
      for (size_t k : {first, ylo, yhi, xlo, xhi, last}) pick[picks++] = k;
      if (!use_x) picks = 4, pick[3] = last;
    }
    if (picks > 0 && !(split && gap)) {
      for (int a = 1; a < picks; ++a)  // at most 6: insertion sort (GCC 12 misreads std::sort's bounds here)
        for (int b = a; b > 0 && pick[b - 1] > pick[b]; --b) std::swap(pick[b - 1], pick[b]);
      for (int k = 0; k < picks; ++k)
        if (runs.back().empty() || runs.back().back() != pick[k]) runs.back().push_back(pick[k]);
    }
    if (split && gap && !runs.back().empty()) runs.emplace_back();
    picks = 0;
    gap = false;
  };
  for (size_t i = 0; i < n; ++i) {
    const long b = bucket(i);
    if (b != current && b != kSameBucket) {
      flush();
      current = b;
    }
    if (!valid(i)) {
      gap = true;
      continue;
    }
    if (picks == 0) {
      first = last = ylo = yhi = xlo = xhi = i;
      picks = 1;
      continue;
    }
    last = i;
    if (y(i) < y(ylo)) ylo = i;
    if (y(i) > y(yhi)) yhi = i;
    if (use_x && x(i) < x(xlo)) xlo = i;
    if (use_x && x(i) > x(xhi)) xhi = i;
  }
  flush();
  return runs;
}

// A line plot as inline SVG, written to `o`. equal_axes keeps metres square (top views).
void svgPlot(std::ostream& o, const std::string& title, const std::string& xlabel, const std::string& ylabel,
             const std::vector<Series>& series, bool equal_axes = false,
             const std::vector<std::vector<std::pair<double, double>>>& polygons = {}, const Marks& marks = {}) {
  const double W = 640, H = equal_axes ? 480 : 260, L = 64, R = 16, Tm = 28, B = 44;
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (const auto& s : series)
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      x0 = std::min(x0, s.x[i]);
      x1 = std::max(x1, s.x[i]);
      y0 = std::min(y0, s.y[i]);
      y1 = std::max(y1, s.y[i]);
    }
  for (const auto& p : polygons)
    for (const auto& [px, py] : p) {
      x0 = std::min(x0, px);
      x1 = std::max(x1, px);
      y0 = std::min(y0, py);
      y1 = std::max(y1, py);
    }
  for (const auto& b : marks.bands)
    for (size_t i = 0; i < b.size(); ++i)
      if (double lo, hi; b.at(i, lo, hi)) {
        x0 = std::min(x0, b.x[i]);
        x1 = std::max(x1, b.x[i]);
        y0 = std::min(y0, lo);
        y1 = std::max(y1, hi);
      }
  if (!std::isfinite(x0)) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  for (const auto& l : marks.lines)
    if (std::isfinite(l.x)) x0 = std::min(x0, l.x), x1 = std::max(x1, l.x);
  if (x1 - x0 < 1e-12) x0 -= 0.5, x1 += 0.5;
  if (y1 - y0 < 1e-12) y0 -= 0.5, y1 += 0.5;
  const double padx = 0.03 * (x1 - x0), pady = 0.08 * (y1 - y0);
  x0 -= padx, x1 += padx, y0 -= pady, y1 += pady;
  const double pw = W - L - R, ph = H - Tm - B;
  if (equal_axes) {
    const double sx = (x1 - x0) / pw, sy = (y1 - y0) / ph, s = std::max(sx, sy);
    const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
    x0 = cx - 0.5 * s * pw, x1 = cx + 0.5 * s * pw, y0 = cy - 0.5 * s * ph, y1 = cy + 0.5 * s * ph;
  }
  auto X = [&](double x) { return L + (x - x0) / (x1 - x0) * pw; };
  auto Y = [&](double y) { return Tm + (1.0 - (y - y0) / (y1 - y0)) * ph; };
  // The bucket of a sample for decimate(): its pixel column when x never decreases, else its share
  // of the indices.
  auto buckets = [&](const Col& x) {
    bool growing = true;
    for (size_t i = 1; i < x.size() && growing; ++i) growing = !(x[i] < x[i - 1]);
    const size_t n = x.size();
    return [growing, n, &x, &X, pw, L](size_t i) -> long {
      if (!growing) return static_cast<long>(i * kColumns / std::max<size_t>(n, 1));
      if (!std::isfinite(x[i])) return kSameBucket;
      return std::clamp(static_cast<long>((X(x[i]) - L) / pw * kColumns), 0L, static_cast<long>(kColumns) - 1);
    };
  };
  o << "<svg class=\"plot\" xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 " << W << " " << H << "\" width=\"" << W
    << "\" height=\"" << H << "\" role=\"img\" aria-label=\"" << esc(title) << "\">\n";
  o << "<text x=\"" << L << "\" y=\"18\" class=\"t\">" << esc(title) << "</text>\n";
  o << "<rect x=\"" << L << "\" y=\"" << Tm << "\" width=\"" << pw << "\" height=\"" << ph << "\" class=\"frame\"/>\n";
  const double sx = tickStep(x1 - x0), sy = tickStep(y1 - y0);
  for (double t = std::ceil(x0 / sx) * sx; t <= x1; t += sx)
    o << "<line x1=\"" << X(t) << "\" x2=\"" << X(t) << "\" y1=\"" << Tm << "\" y2=\"" << Tm + ph
      << "\" class=\"grid\"/><text x=\"" << X(t) << "\" y=\"" << Tm + ph + 16
      << "\" class=\"tick\" text-anchor=\"middle\">" << num(std::abs(t) < 1e-12 ? 0 : t, sx < 0.01 ? 3 : 2)
      << "</text>\n";
  for (double t = std::ceil(y0 / sy) * sy; t <= y1; t += sy)
    o << "<line x1=\"" << L << "\" x2=\"" << L + pw << "\" y1=\"" << Y(t) << "\" y2=\"" << Y(t)
      << "\" class=\"grid\"/><text x=\"" << L - 6 << "\" y=\"" << Y(t) + 4 << "\" class=\"tick\" text-anchor=\"end\">"
      << num(std::abs(t) < 1e-12 ? 0 : t, sy < 0.01 ? 3 : 2) << "</text>\n";
  o << "<text x=\"" << L + pw / 2 << "\" y=\"" << H - 6 << "\" class=\"lab\" text-anchor=\"middle\">" << esc(xlabel)
    << "</text>\n";
  o << "<text x=\"14\" y=\"" << Tm + ph / 2 << "\" class=\"lab\" text-anchor=\"middle\" transform=\"rotate(-90 14 "
    << Tm + ph / 2 << ")\">" << esc(ylabel) << "</text>\n";
  for (const auto& sh : marks.shades) {
    const double a = std::max(sh.x0, x0), b = std::min(sh.x1, x1);
    if (!(b > a)) continue;
    o << "<rect class=\"shade " << sh.cls << "\" x=\"" << num(X(a), 1) << "\" y=\"" << Tm << "\" width=\""
      << num(X(b) - X(a), 1) << "\" height=\"" << ph << "\"/><text class=\"mark-label\" x=\"" << num(X(a) + 3, 1)
      << "\" y=\"" << Tm + ph - 5 << "\">" << esc(sh.label) << "</text>\n";
  }
  for (const auto& b : marks.bands) {
    // Runs of finite steps (no support in flight), decimated like the series: the upper bound keeps
    // its peaks, the lower bound its troughs.
    const size_t n = b.size();
    auto valid = [&](size_t i) {
      double lo, hi;
      return b.at(i, lo, hi);
    };
    auto lo = [&](size_t i) {
      double l, h;
      b.at(i, l, h);
      return l;
    };
    auto hi = [&](size_t i) {
      double l, h;
      b.at(i, l, h);
      return h;
    };
    auto none = [](size_t) { return 0.0; };
    const auto bucket = buckets(b.x);
    const auto up = decimate(n, bucket, valid, hi, none, false, true),
               down = decimate(n, bucket, valid, lo, none, false, true);
    for (size_t k = 0; k < up.size() && k < down.size(); ++k) {
      if (up[k].empty() || down[k].empty()) continue;
      if (b.cls == "support") {
        o << "<polygon class=\"band support\" points=\"";
        for (size_t i : up[k]) o << num(X(b.x[i]), 1) << "," << num(Y(hi(i)), 1) << " ";
        for (auto it = down[k].rbegin(); it != down[k].rend(); ++it)
          o << num(X(b.x[*it]), 1) << "," << num(Y(lo(*it)), 1) << " ";
        o << "\"/>\n";
      } else {
        for (const auto* run : {&down[k], &up[k]}) {
          o << "<polyline class=\"band " << b.cls << "\" points=\"";
          for (size_t i : *run) o << num(X(b.x[i]), 1) << "," << num(Y(run == &up[k] ? hi(i) : lo(i)), 1) << " ";
          o << "\"/>\n";
        }
      }
    }
  }
  for (size_t k = 0; k < polygons.size(); ++k) {
    o << "<polygon class=\"" << (k == 0 ? "support" : "shrunk") << "\" points=\"";
    for (const auto& [px, py] : polygons[k]) o << X(px) << "," << Y(py) << " ";
    o << "\"/>\n";
  }
  double lx = L + 8;
  for (const auto& s : series) {
    const size_t n = std::min(s.x.size(), s.y.size());
    o << "<polyline fill=\"none\" stroke=\"" << s.color << "\" stroke-width=\"1.4\""
      << (s.dashed ? " stroke-dasharray=\"5,3\"" : "") << " points=\"";
    auto valid = [&](size_t i) { return std::isfinite(s.x[i]) && std::isfinite(s.y[i]); };
    const auto runs = decimate(
        n, buckets(s.x), valid, [&](size_t i) { return s.y[i]; }, [&](size_t i) { return s.x[i]; }, true, false);
    for (size_t i : runs.front()) o << num(X(s.x[i]), 1) << "," << num(Y(s.y[i]), 1) << " ";
    o << "\"/>\n";
    if (s.name.empty()) continue;  // a series without a legend entry (e.g. the second support bound)
    o << "<rect x=\"" << lx << "\" y=\"" << Tm + 6 << "\" width=\"12\" height=\"3\" fill=\"" << s.color
      << "\"/><text x=\"" << lx + 16 << "\" y=\"" << Tm + 11 << "\" class=\"leg\">" << esc(s.name) << "</text>\n";
    lx += 24 + 7.0 * s.name.size();
  }
  for (const auto& b : marks.bands) {
    if (b.name.empty()) continue;
    o << "<rect x=\"" << lx << "\" y=\"" << Tm + 4 << "\" width=\"12\" height=\"7\" class=\"band " << b.cls
      << "\"/><text x=\"" << lx + 16 << "\" y=\"" << Tm + 11 << "\" class=\"leg\">" << esc(b.name) << "</text>\n";
    lx += 24 + 7.0 * b.name.size();
  }
  for (size_t k = 0; k < marks.lines.size(); ++k) {
    const VLine& l = marks.lines[k];
    if (!std::isfinite(l.x)) continue;
    const double px = X(l.x), py = Tm + ph - 18 - 13.0 * k;
    const bool left = px > L + pw - 120;  // the label on the line's left near the right edge
    o << "<line class=\"mark " << l.cls << "\" data-t=\"" << num(l.x, 4) << "\" x1=\"" << num(px, 1) << "\" x2=\""
      << num(px, 1) << "\" y1=\"" << Tm << "\" y2=\"" << Tm + ph << "\"/><text class=\"mark-label " << l.cls
      << "\" x=\"" << num(left ? px - 3 : px + 3, 1) << "\" y=\"" << py << "\"" << (left ? " text-anchor=\"end\"" : "")
      << ">" << esc(l.label) << "</text>\n";
  }
  o << "</svg>\n";
}

std::string svgPlot(const std::string& title, const std::string& xlabel, const std::string& ylabel,
                    const std::vector<Series>& series, bool equal_axes = false,
                    const std::vector<std::vector<std::pair<double, double>>>& polygons = {}, const Marks& marks = {}) {
  std::ostringstream o;
  svgPlot(o, title, xlabel, ylabel, series, equal_axes, polygons, marks);
  return o.str();
}

Col column(const Table& t, int c) {
  return t.cols > c ? Col(t.data.data() + c, static_cast<size_t>(t.cols), static_cast<size_t>(t.rows())) : Col();
}

std::vector<std::pair<double, double>> polygonRow(const RunTable& t, const Table& n, int row) {
  std::vector<std::pair<double, double>> p;
  for (int k = 0; k < static_cast<int>(n(row, 0)); ++k) p.emplace_back(t(row, 2 * k), t(row, 2 * k + 1));
  return p;
}

// The support's extent along `axis` (0 x, 1 y) at every step: the true support and the one shrunk by
// the margin (the filter's bound), as bands for the ZMP-over-time plots. No support (flight): NaN.
std::vector<Band> supportBands(const ClipResult& r, const Col& t, int axis) {
  return {Band{"support", "support", t, &r.support, &r.support_count, axis},
          Band{"support less the margin", "shrunk", t, &r.support_shrunk, &r.support_shrunk_count, axis}};
}

// The times every time plot marks: the lead-in (shaded), where the output stops following the clip
// (its end, then the lead-out and the return to standing; or, stopped, usable_until, where the stop
// begins) and where the filter lost balance.
Marks timeMarks(const ClipResult& r, const FeasibilityReport& rep) {
  Marks m;
  if (r.lead_in > 0) m.shades.push_back({0.0, r.lead_in, "lead-in from standing", "lead-in"});
  if (rep.stopped)
    m.lines.push_back({rep.usable_until, "usable until: the stop begins", "usable"});
  else if (!rep.lost && r.clip_end > 0)
    m.lines.push_back({r.clip_end, "clip ends: lead-out, return to standing", "end"});
  if (rep.lost) m.lines.push_back({rep.lost_at, "balance lost", "lost"});
  return m;
}

// The caption under the time plots of a clip that lost balance.
std::string lossCaption(const FeasibilityReport& rep) {
  if (!rep.lost) return "";
  if (rep.stopped)
    return "<p class=\"cap stop-note\">Stopped before the loss: the output follows the clip until t = " +
           num(rep.usable_until, 2) +
           " s (\"usable until\"); past it the output, and the reference drawn, is the stop (the clip cut there, "
           "brought to rest "
           "and back to standing), not the clip. The clip itself loses balance at t = " +
           num(rep.lost_at, 2) + " s (\"balance lost\").</p>\n";
  return "<p class=\"cap stop-note\">The output ends where the filter lost balance, at t = " + num(rep.lost_at, 2) +
         " s (\"balance lost\"), still moving: nothing past it is balanced.</p>\n";
}

const char* verdictLabel(Verdict v) {
  switch (v) {
    case Verdict::FeasibleAsIs: return "Feasible as is";
    case Verdict::FeasibleAfterFiltering: return "Feasible after filtering";
    case Verdict::Infeasible: return "Infeasible";
  }
  return "?";
}

const char* kStyle = R"(body{font:14px/1.45 system-ui,sans-serif;margin:24px auto;max-width:1340px;color:#222}
h1{font-size:22px;margin:0 0 4px}h2{font-size:17px;margin:26px 0 8px}
.v{display:inline-block;padding:2px 10px;border-radius:10px;font-weight:600;color:#fff}
.feasible_as_is{background:#2e7d32}.feasible_after_filtering{background:#1565c0}.infeasible{background:#c62828}.failed{background:#6d4c41}
table{border-collapse:collapse;margin:6px 0}td,th{padding:3px 10px;border-bottom:1px solid #ddd;text-align:left}
td.n{text-align:right;font-variant-numeric:tabular-nums}.grid2{display:flex;flex-wrap:wrap;gap:12px}
svg.plot{background:#fff;border:1px solid #ddd}.t{font-weight:600;font-size:13px}.tick{font-size:10px;fill:#555}
.lab{font-size:11px;fill:#333}.leg{font-size:11px}.frame{fill:none;stroke:#888}.grid{stroke:#eee}
.support{fill:#c8e6c9;stroke:#2e7d32}.shrunk{fill:none;stroke:#2e7d32;stroke-dasharray:4,3}
.band.support{fill:#c8e6c9;fill-opacity:.55;stroke:none}.band.shrunk{fill:none;stroke:#2e7d32;stroke-width:1;stroke-dasharray:4,3}
.shade.lead-in{fill:#eceff1}.mark{stroke-width:1.2}.mark.end{stroke:#555;stroke-dasharray:6,3}.mark.usable{stroke:#ef6c00;stroke-dasharray:6,3}
.mark.lost{stroke:#c62828;stroke-width:1.6}.mark-label{font-size:10px;fill:#555}.mark-label.lost{fill:#c62828;font-weight:600}
.mark-label.usable{fill:#ef6c00}.cap{color:#444;max-width:1300px}.stopped{background:#ef6c00}
.bar{fill:#1565c0}.bar.pos{fill:#2e7d32}.bar.vel{fill:#ef6c00}.bar.tor{fill:#1565c0}.bar.rest{fill:#bdbdbd}.bar.hot{fill:#c62828}
.limit{stroke:#c62828}.stance{fill:#6a1b9a;fill-opacity:.7}
.sim-stands{background:#2e7d32}.sim-tips{background:#ef6c00}.sim-slides{background:#ef6c00}.sim-falls{background:#c62828})";

// The actor's contact phases (FeasibilityReport::actor_stance) as two bars in output time, stance
// filled, over the clip's span (from clip_start): when the actor stands on each foot while the robot,
// in upper-body mode, keeps both planted.
std::string contactStrip(const FeasibilityReport& rep) {
  const double W = 680, L = 60, R = 20, row = 18, top = 24, span = std::max(rep.clip_duration, 1e-9);
  const double H = top + 2 * row + 30;
  auto x = [&](double ts) { return L + (W - L - R) * std::clamp(ts / span, 0.0, 1.0); };
  std::ostringstream o;
  o << "<svg class=\"plot contacts\" id=\"actor-contacts\" xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W
    << "\" height=\"" << H << "\" viewBox=\"0 0 " << W << " " << H << "\">";
  o << "<text class=\"t\" x=\"" << L << "\" y=\"16\">the actor's feet: stance (filled) and swing</text>";
  const char* name[2] = {"right", "left"};
  for (int s = 0; s < 2; ++s) {
    const double y = top + s * row;
    o << "<text class=\"lab\" x=\"" << L - 6 << "\" y=\"" << num(y + 12, 1) << "\" text-anchor=\"end\">" << name[s]
      << "</text><rect class=\"frame\" x=\"" << L << "\" y=\"" << y << "\" width=\"" << W - L - R << "\" height=\""
      << row - 4 << "\"/>";
    for (const auto& [b, e] : rep.actor_stance[s])
      o << "<rect class=\"stance\" x=\"" << num(x(b), 1) << "\" y=\"" << y << "\" width=\""
        << num(std::max(0.5, x(e) - x(b)), 1) << "\" height=\"" << row - 4 << "\"/>";
  }
  const double step = tickStep(span), ya = top + 2 * row + 2;
  for (double ts = 0; ts <= span + 1e-9; ts += step)
    o << "<text class=\"tick\" x=\"" << num(x(ts), 1) << "\" y=\"" << num(ya + 10, 1) << "\" text-anchor=\"middle\">"
      << num(rep.clip_start + ts, step < 1 ? 1 : 0) << "</text>";
  o << "<text class=\"lab\" x=\"" << num(0.5 * (L + W - R), 1) << "\" y=\"" << num(ya + 24, 1)
    << "\" text-anchor=\"middle\">time (s)</text></svg>\n";
  return o.str();
}

// An inline plot as a file of its own: the page's style goes inside the <svg>.
std::string standaloneSvg(const std::string& svg) {
  const size_t close = svg.find('>');
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n" + svg.substr(0, close + 1) + "\n<style>" +
         "svg{font:13px system-ui,sans-serif;background:#fff}" + kStyle + "</style>" + svg.substr(close + 1);
}

struct Figure {
  std::string id, svg;
};

// The MuJoCo replays: verdicts, then simulated CoP against the ZMP mrac computed, for the filtered
// output and the unfiltered reference replayed the same way (paper figs. 8, 9).
template <typename Fig>
void verificationSection(std::ostream& o, const ClipResult& r, const verify::Verification& v, const Marks& marks,
                         Fig&& fig) {
  o << "<h2 id=\"verify\">Simulated in MuJoCo " << esc(v.simulator) << "</h2>\n";
  auto verdicts = [&](const char* what, const verify::ReplayResult& rr, const verify::CopAgreement& a) {
    o << "<p>" << what << ": <span class=\"v sim-" << verify::replayVerdictName(rr.verdict) << "\" id=\"verify-" << what
      << "\">" << verify::replayVerdictName(rr.verdict) << "</span> (simulated CoP vs ZMP: median "
      << num(100 * a.median, 2) << " cm, 95th percentile " << num(100 * a.p95, 2) << " cm)</p>\n<ul>\n";
    for (const auto& why : rr.reasons) o << "<li>" << esc(why) << "</li>\n";
    o << "</ul>\n";
  };
  verdicts("filtered", v.filtered, v.filtered_agreement);
  if (v.has_reference) verdicts("reference", v.reference, v.reference_agreement);
  o << "<div class=\"grid2\">\n";
  auto plots = [&](const std::string& id, const char* what, const verify::ReplayResult& rr, const Table& zmp) {
    const Col ts = column(rr.series.time, 0), tz = column(r.time, 0);
    for (int c = 0; c < 2; ++c)
      o << fig(id + (c ? "_y" : "_x"), svgPlot(std::string(what) + ": simulated CoP vs ZMP " + (c ? "y" : "x"),
                                               "time (s)", c ? "y (m)" : "x (m)",
                                               {{"mrac ZMP", "#1565c0", tz, column(zmp, c), true},
                                                {"MuJoCo CoP", "#2e7d32", ts, column(rr.series.cop, c)}},
                                               false, {}, marks));
  };
  plots("sim_filtered_cop", "filtered", v.filtered, r.zmp_output);
  if (v.has_reference) plots("sim_reference_cop", "reference", v.reference, r.zmp_reference);
  {
    std::vector<Series> slip;
    const Col ts = column(v.filtered.series.time, 0);
    slip.push_back({"filtered right", "#6a1b9a", ts, column(v.filtered.series.slip[0], 0)});
    slip.push_back({"filtered left", "#00838f", ts, column(v.filtered.series.slip[1], 0)});
    if (v.has_reference) {
      const Col tr = column(v.reference.series.time, 0);
      slip.push_back({"reference right", "#ba68c8", tr, column(v.reference.series.slip[0], 0), true});
      slip.push_back({"reference left", "#4dd0e1", tr, column(v.reference.series.slip[1], 0), true});
    }
    o << fig("sim_slip", svgPlot("simulated foot slip", "time (s)", "slip (m)", slip, false, {}, marks));
    std::vector<Series> tilt{{"filtered", "#1565c0", ts, column(v.filtered.series.base_error, 0)}};
    if (v.has_reference)
      tilt.push_back(
          {"reference", "#ef6c00", column(v.reference.series.time, 0), column(v.reference.series.base_error, 0), true});
    o << fig("sim_pelvis_error",
             svgPlot("simulated pelvis orientation error", "time (s)", "error (rad)", tilt, false, {}, marks));
  }
  o << "</div>\n";
}

// The closed loop (MRAC's torques driving the simulated robot, the measured state fed back): the
// actual ZMP (MuJoCo's CoP) against the desired-motion ZMP (paper fig. 8) and against the modified
// ZMP (fig. 9), with the bounds of the support; feet, torso and torques.
template <typename Fig>
void closedLoopSection(std::ostream& o, const ClipResult& r, const verify::ClosedLoopResult& c, const Marks& marks,
                       Fig&& fig) {
  const verify::ReplayResult& rr = c.replay;
  const char* verdict = verify::replayVerdictName(rr.verdict);
  o << "<h2 id=\"closed-loop\">Closed loop in MuJoCo " << esc(c.simulator) << ": MRAC's torques drive the robot</h2>\n";
  o << "<p>The filter runs at " << num(c.control_rate, 0) << " Hz on the measured state (" << c.substeps
    << " MuJoCo steps per control step, torques held), " << verify::modificationName(c.modification)
    << " modification, margin " << num(100 * c.support_margin, 1) << " cm: <span class=\"v sim-" << verdict
    << "\" id=\"verify-closed-loop\">" << verdict << "</span></p>\n<ul>\n";
  for (const auto& why : rr.reasons) o << "<li>" << esc(why) << "</li>\n";
  if (!c.note.empty()) o << "<li>" << esc(c.note) << "</li>\n";
  o << "</ul>\n<table>\n";
  auto row = [&](const std::string& k, const std::string& v) {
    o << "<tr><td>" << esc(k) << "</td><td class=\"n\">" << v << "</td></tr>\n";
  };
  row("actual ZMP (CoP) vs modified ZMP: median / 95th percentile",
      num(100 * c.output_agreement.median, 3) + " / " + num(100 * c.output_agreement.p95, 3) + " cm");
  row("actual ZMP (CoP) vs desired-motion ZMP: median / 95th percentile",
      num(100 * c.reference_agreement.median, 3) + " / " + num(100 * c.reference_agreement.p95, 3) + " cm");
  row("control steps measured", std::to_string(rr.series.time.rows()));
  o << "</table>\n<div class=\"grid2\">\n";
  const Col ts = column(rr.series.time, 0);
  // The true support's extent along each axis (the feet do not move), as two flat lines.
  double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
  if (r.steps() > 0)
    for (const auto& [px, py] : polygonRow(r.support, r.support_count, 0)) {
      lo[0] = std::min(lo[0], px), hi[0] = std::max(hi[0], px);
      lo[1] = std::min(lo[1], py), hi[1] = std::max(hi[1], py);
    }
  const std::vector<double> span = ts.empty() ? std::vector<double>{} : std::vector<double>{ts.front(), ts.back()};
  for (int fign = 8; fign <= 9; ++fign)
    for (int a = 0; a < 2; ++a) {
      const Table& z = fign == 8 ? c.filter.zmp_reference : c.filter.zmp_output;
      std::vector<Series> s{
          {"actual (MuJoCo CoP)", "#2e7d32", ts, column(rr.series.cop, a)},
          {fign == 8 ? "desired motion" : "modified", fign == 8 ? "#ef6c00" : "#1565c0", ts, column(z, a), true}};
      const std::vector<double> low{lo[a], lo[a]}, high{hi[a], hi[a]};  // outlive s (Series are views)
      if (std::isfinite(lo[a]) && !span.empty()) {
        s.push_back({"support", "#999", span, low, true});
        s.push_back({"", "#999", span, high, true});
      }
      o << fig("closed_loop_fig" + std::to_string(fign) + (a ? "_y" : "_x"),
               svgPlot(std::string("fig. ") + std::to_string(fign) + ": actual vs " +
                           (fign == 8 ? "desired-motion" : "modified") + " ZMP " + (a ? "y (lateral)" : "x (fore/aft)"),
                       "time (s)", a ? "y (m)" : "x (m)", s, false, {}, marks));
    }
  o << fig("closed_loop_feet", svgPlot("closed loop: foot slip and highest sole corner", "time (s)", "m",
                                       {{"slip right", "#6a1b9a", ts, column(rr.series.slip[0], 0)},
                                        {"slip left", "#00838f", ts, column(rr.series.slip[1], 0)},
                                        {"lift right", "#ba68c8", ts, column(c.filter.lift[0], 0), true},
                                        {"lift left", "#4dd0e1", ts, column(c.filter.lift[1], 0), true}},
                                       false, {}, marks));
  o << fig("closed_loop_torso", svgPlot("closed loop: pelvis to the modified torso (m), pelvis orientation error (rad)",
                                        "time (s)", "m, rad",
                                        {{"position error", "#c62828", ts, column(c.filter.torso_error, 0)},
                                         {"orientation error", "#555", ts, column(rr.series.base_error, 0), true}},
                                        false, {}, marks));
  o << fig("closed_loop_torque",
           svgPlot("closed loop: largest |torque| / limit", "time (s)", "use",
                   {{"torque use", "#1565c0", ts, column(rr.series.torque_use, 0)}}, false, {}, marks));
  o << "</div>\n";
}

}  // namespace

// The page; every plot is also handed to `figures` (id, SVG) when given.
static void buildReport(std::ostream& o, const Robot& robot, const ClipResult& r, const FeasibilityReport& rep,
                        const std::string& clip, const verify::Verification* ver,
                        const verify::ClosedLoopResult* closed_loop, std::vector<Figure>* figures,
                        const std::vector<double>& snapshot_times = {}, const LandmarkTrack* actor = nullptr,
                        const std::vector<int>* step = nullptr, int steps = 0) {
  const Col t = column(r.time, 0);
  auto fig = [&](const std::string& id, const std::string& svg) {
    if (figures) figures->push_back({id, svg});
    return svg;
  };
  o << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">" << kReportCsp
    << "<title>mrac report: " << esc(clip) << "</title><style>" << kStyle << "</style></head><body>\n";
  o << "<h1>" << esc(clip) << "</h1>\n<p>robot <b>" << esc(robot.model.name) << "</b>, " << rep.steps << " steps at "
    << num(rep.rate, 0) << " Hz (" << num(rep.duration, 2) << " s), mrac " << MRAC_VERSION << "</p>\n";
  o << "<p><span class=\"v " << verdictName(rep.verdict) << "\" id=\"verdict\" data-verdict=\""
    << verdictName(rep.verdict) << "\">" << verdictLabel(rep.verdict) << "</span>";
  if (rep.stopped)
    o << " <span class=\"v stopped\" id=\"stopped\" data-stopped=\"true\">Stopped before the loss</span>";
  o << "</p>\n<ul>\n";
  for (const auto& why : rep.reasons) o << "<li>" << esc(why) << "</li>\n";
  o << "</ul>\n";
  if (!rep.tasks.empty())
    o << "<p class=\"tasks\">Task mode <b>" << esc(rep.tasks) << "</b>: " << esc(rep.tasks_reason) << ".</p>\n";
  if (!rep.actor_contacts.empty())
    o << "<p class=\"contacts\">Contact phases: " << esc(rep.actor_contacts) << ".</p>\n"
      << fig("actor_contacts", contactStrip(rep));
  o << "<h2>Summary</h2>\n<table>\n";
  auto row = [&](const std::string& k, const std::string& v) {
    o << "<tr><td>" << esc(k) << "</td><td class=\"n\">" << v << "</td></tr>\n";
  };
  row("reference ZMP outside the shrunk support", num(rep.reference_time_outside, 3) + " s");
  row("largest reference excursion", num(100 * rep.reference_max_excursion, 2) + " cm");
  row("filtered ZMP margin (smallest)", num(100 * rep.output_min_margin, 2) + " cm");
  row("time in modification", num(rep.modified_time, 3) + " s");
  row("largest torso modification",
      num(100 * rep.max_torso_shift, 2) + " cm, " + num(rep.max_torso_rotation * 180 / M_PI, 2) + " deg");
  row("longest synchronisation", num(rep.longest_synchronisation, 3) + " s");
  row("flight", num(rep.flight_time, 3) + " s");
  row("peak joint position / velocity / torque use",
      num(100 * rep.peak.position, 0) + " / " + num(100 * rep.peak.velocity, 0) + " / " +
          num(100 * rep.peak.torque, 0) + " % (torque peak: " + esc(rep.peak.name) + ")");
  row("friction use right / left", num(rep.friction_use[0], 3) + " / " + num(rep.friction_use[1], 3));
  row("max yaw moment right / left", num(rep.max_yaw_moment[0], 2) + " / " + num(rep.max_yaw_moment[1], 2) + " N m");
  row("torso residual f_t (max)", num(rep.max_f_t, 9));
  if (rep.ik_available) {
    row("IK hand error median right / left",
        num(100 * rep.ik_hand_error_median[0], 2) + " / " + num(100 * rep.ik_hand_error_median[1], 2) + " cm");
    row("IK hand error 95th percentile right / left",
        num(100 * rep.ik_hand_error_p95[0], 2) + " / " + num(100 * rep.ik_hand_error_p95[1], 2) + " cm");
    row("self-collision clearance (min)",
        num(100 * rep.ik_min_capsule_distance, 2) + " cm (margin " + num(100 * rep.collision_margin, 1) + " cm)");
    row("IK steps not converged / torso limited",
        std::to_string(rep.ik_not_converged) + " / " + std::to_string(rep.ik_torso_limited));
  }
  o << "</table>\n";
  if (!figures && r.steps() > 0) {  // the robot in motion (robot_viewer.hpp): the page only, not a figure
    o << "<h2>The robot in motion</h2>\n";
    writeRobotViewer(o, robot, r, actor, {}, step, steps);
  }

  const Marks marks = timeMarks(r, rep);
  const std::string caption = lossCaption(rep);
  o << "<h2>ZMP</h2>\n" << caption << "<div class=\"grid2\">\n";
  {
    std::vector<std::vector<std::pair<double, double>>> polys;
    if (r.steps() > 0) {
      polys.push_back(polygonRow(r.support, r.support_count, 0));
      polys.push_back(polygonRow(r.support_shrunk, r.support_shrunk_count, 0));
    }
    o << fig("zmp_top", svgPlot("ZMP and support from above", "x (m)", "y (m)",
                                {{"reference", "#ef6c00", column(r.zmp_reference, 0), column(r.zmp_reference, 1), true},
                                 {"filtered", "#1565c0", column(r.zmp_output, 0), column(r.zmp_output, 1)}},
                                true, polys));
    for (int a = 0; a < 2; ++a) {
      Marks zm = marks;
      zm.bands = supportBands(r, t, a);
      o << fig(a ? "zmp_y" : "zmp_x", svgPlot(a ? "ZMP y (lateral) over time" : "ZMP x (fore/aft) over time",
                                              "time (s)", a ? "y (m)" : "x (m)",
                                              {{"reference", "#ef6c00", t, column(r.zmp_reference, a), true},
                                               {"filtered", "#1565c0", t, column(r.zmp_output, a)}},
                                              false, {}, zm));
    }
  }
  o << "</div>\n<h2>Torso: desired vs modified</h2>\n" << caption << "<div class=\"grid2\">\n";
  o << fig("torso_x", svgPlot("torso fore/aft position", "time (s)", "x (m)",
                              {{"desired", "#555", t, column(r.torso_desired, 0)},
                               {"modified", "#c62828", t, column(r.torso_modified, 0), true}},
                              false, {}, marks));
  o << fig("torso_y", svgPlot("torso lateral position", "time (s)", "y (m)",
                              {{"desired", "#555", t, column(r.torso_desired, 1)},
                               {"modified", "#c62828", t, column(r.torso_modified, 1), true}},
                              false, {}, marks));
  // The modification δ itself (torso/delta: modified − desired, rotation vector then position), and of
  // it the torso preview's part (torso/preview) when the output was filtered with one.
  {
    std::vector<Series> shift = {{"δx (fore/aft)", "#c62828", t, column(r.delta, 3)},
                                 {"δy (lateral)", "#1565c0", t, column(r.delta, 4)}};
    bool previewed = r.preview.rows() == r.steps();
    if (previewed) {
      previewed = false;
      for (double x : r.preview.data) previewed |= x != 0.0;
    }
    if (previewed) {
      shift.push_back({"of it the preview, x", "#c62828", t, column(r.preview, 0), true});
      shift.push_back({"of it the preview, y", "#1565c0", t, column(r.preview, 1), true});
    }
    o << fig("torso_delta_shift", svgPlot("torso modification δ: horizontal shift (modified − desired)", "time (s)",
                                          "m", shift, false, {}, marks));
  }
  o << fig("torso_delta_rotation", svgPlot("torso modification δ: rotation (rotation vector)", "time (s)", "rad",
                                           {{"δ roll (x)", "#c62828", t, column(r.delta, 0)},
                                            {"δ pitch (y)", "#1565c0", t, column(r.delta, 1)},
                                            {"δ yaw (z)", "#555", t, column(r.delta, 2), true}},
                                           false, {}, marks));
  o << "</div>\n<h2>Snapshots (the robot drawn from the recorded q)</h2>\n";
  if (r.steps() > 0) {
    SnapshotOptions so;
    so.times = snapshot_times;
    o << fig("snapshots", robotSnapshotsSvg(robot, r, so));
  }
  o << "<h2>Feet</h2>\n" << caption << "<div class=\"grid2\">\n";
  o << fig("foot_zmp_x", svgPlot("foot ZMPs x", "time (s)", "x (m)",
                                 {{"right", "#6a1b9a", t, column(r.foot_zmp[0], 0)},
                                  {"left", "#00838f", t, column(r.foot_zmp[1], 0)}},
                                 false, {}, marks));
  o << fig("foot_zmp_y", svgPlot("foot ZMPs y", "time (s)", "y (m)",
                                 {{"right", "#6a1b9a", t, column(r.foot_zmp[0], 1)},
                                  {"left", "#00838f", t, column(r.foot_zmp[1], 1)}},
                                 false, {}, marks));
  o << fig("foot_forces", svgPlot("foot forces", "time (s)", "force (N)",
                                  {{"right fz", "#6a1b9a", t, column(r.foot_force[0], 2)},
                                   {"left fz", "#00838f", t, column(r.foot_force[1], 2)},
                                   {"right fx", "#ba68c8", t, column(r.foot_force[0], 0), true},
                                   {"left fx", "#4dd0e1", t, column(r.foot_force[1], 0), true}},
                                  false, {}, marks));
  o << "</div>\n";
  if (ver) verificationSection(o, r, *ver, marks, fig);
  if (closed_loop) closedLoopSection(o, r, *closed_loop, marks, fig);
  o << "<h2>Joint limit use (peak fraction)</h2>\n";
  {
    // Per joint, three bars: peak position (of the half range from the centre), velocity and torque
    // use, the limit at 1. A joint that rests at a position bound in the standing posture is marked,
    // its position bar grey: that is its design (FeasibilityReport: not a limit reached).
    const int n = static_cast<int>(rep.joints.size());
    const double bw = 820, rowh = 22, lw = 150, top = 40, bottom = top + 6 + rowh * n, H = bottom + 16, full = 400,
                 scale = 1.2;
    o << "<svg class=\"plot\" id=\"joint_limit_use\" xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 " << bw << " "
      << H << "\" width=\"" << bw << "\" height=\"" << H
      << "\" role=\"img\" aria-label=\"joint limit use\">\n<text x=\"4\" y=\"16\" class=\"t\">peak position, velocity "
         "and torque use per "
         "joint (1 = limit)</text>\n";
    double lx = lw;
    for (const auto& [cls, name] : {std::pair<const char*, const char*>{"pos", "position"},
                                    {"vel", "velocity"},
                                    {"tor", "torque"},
                                    {"rest", "rests at its limit (standing posture)"}}) {
      o << "<rect class=\"bar " << cls << "\" x=\"" << lx << "\" y=\"24\" width=\"12\" height=\"6\"/><text x=\""
        << lx + 16 << "\" y=\"31\" class=\"leg\">" << name << "</text>\n";
      lx += 28 + 6.5 * std::string(name).size();
    }
    const char* kinds[3] = {"pos", "vel", "tor"};
    for (int j = 0; j < n; ++j) {
      const JointUse& u = rep.joints[j];
      const double y = top + rowh * j, uses[3] = {u.position, u.velocity, u.torque};
      o << "<g class=\"joint\" data-joint=\"" << esc(u.name) << "\""
        << (u.rests_at_limit ? " data-rests-at-limit=\"true\"" : "") << "><text x=\"" << lw - 6 << "\" y=\"" << y + 14
        << "\" class=\"tick\" text-anchor=\"end\">" << esc(u.name) << "</text>";
      for (int k = 0; k < 3; ++k) {
        const double w = std::min(scale, uses[k]) / scale * full, by = y + 2 + 6 * k;
        const bool rest = k == 0 && u.rests_at_limit;
        o << "<rect class=\"bar " << (rest ? "rest" : kinds[k]) << (!rest && uses[k] > 1 + 1e-9 ? " hot" : "")
          << "\" x=\"" << lw << "\" y=\"" << by << "\" width=\"" << num(w, 1) << "\" height=\"5\" data-use=\""
          << num(uses[k], 3) << "\"/>";
      }
      const double peak = std::max({u.rests_at_limit ? 0.0 : u.position, u.velocity, u.torque});
      o << "<text x=\"" << num(lw + std::min(scale, std::max({u.position, u.velocity, u.torque})) / scale * full + 4, 1)
        << "\" y=\"" << y + 14 << "\" class=\"tick\">" << num(100 * peak, 0) << " %"
        << (u.rests_at_limit ? " · position: rests at its limit (standing posture), not counted" : "")
        << "</text></g>\n";
    }
    o << "<line class=\"limit\" x1=\"" << num(lw + full / scale, 1) << "\" x2=\"" << num(lw + full / scale, 1)
      << "\" y1=\"" << top - 4 << "\" y2=\"" << bottom << "\"/><text x=\"" << num(lw + full / scale, 1) << "\" y=\""
      << H - 4 << "\" class=\"tick\" text-anchor=\"middle\">100 %</text>\n</svg>\n";
  }
  o << "<table><tr><th>joint</th><th>position</th><th>velocity</th><th>torque</th><th></th></tr>\n";
  for (const auto& u : rep.joints)
    o << "<tr><td>" << esc(u.name) << "</td><td class=\"n\">" << num(u.position, 2) << "</td><td class=\"n\">"
      << num(u.velocity, 2) << "</td><td class=\"n\">" << num(u.torque, 2) << "</td><td>"
      << (u.rests_at_limit ? "rests at its limit (standing posture)" : "") << "</td></tr>\n";
  o << "</table>\n</body></html>\n";
}

namespace {
// The page of `r` drawn from its page rows (page_record.hpp), or from every row: a short record, or
// one with a verification (its series are the whole record's).
template <typename Build>
void fromPageRows(const ClipResult& r, bool verified, const std::vector<double>& snapshot_times, Build&& build) {
  if (verified || r.steps() <= kPageAllSteps) return build(r, nullptr, 0, snapshot_times);
  const PageRecord p = pageRecord(r, snapshot_times);
  build(p.rows, &p.step, p.steps, p.snapshot_times);
}
}  // namespace

std::string htmlReport(const Robot& robot, const ClipResult& r, const FeasibilityReport& rep, const std::string& clip,
                       const verify::Verification* verification, const verify::ClosedLoopResult* closed_loop,
                       const std::vector<double>& snapshot_times, const LandmarkTrack* actor) {
  std::ostringstream o;
  fromPageRows(r, verification || closed_loop, snapshot_times, [&](const ClipResult& rows, auto step, int n, auto& t) {
    buildReport(o, robot, rows, rep, clip, verification, closed_loop, nullptr, t, actor, step, n);
  });
  return o.str();
}

void writeHtmlReport(const std::string& path, const Robot& robot, const ClipResult& r, const FeasibilityReport& rep,
                     const std::string& clip, const verify::Verification* verification,
                     const verify::ClosedLoopResult* closed_loop, const std::vector<double>& snapshot_times,
                     const LandmarkTrack* actor) {
  AtomicTextFile f(path);
  fromPageRows(r, verification || closed_loop, snapshot_times, [&](const ClipResult& rows, auto step, int n, auto& t) {
    buildReport(f.stream(), robot, rows, rep, clip, verification, closed_loop, nullptr, t, actor, step, n);
  });
  f.commit();
}

void writeHtmlReportFromOutput(const std::string& path, const Robot& robot, const std::string& h5,
                               const ClipResult& scalars, const FeasibilityReport& rep, const std::string& clip,
                               const LandmarkTrack* actor) {
  const PageRecord p = pageRecordFromOutput(h5, scalars, robot.model.nq);
  AtomicTextFile f(path);
  buildReport(f.stream(), robot, p.rows, rep, clip, nullptr, nullptr, nullptr, p.snapshot_times, actor,
              p.everyRow() ? nullptr : &p.step, p.steps);
  f.commit();
}

std::vector<std::pair<std::string, std::string>> reportFigures(const Robot& robot, const ClipResult& r,
                                                               const FeasibilityReport& rep,
                                                               const verify::Verification* verification,
                                                               const verify::ClosedLoopResult* closed_loop,
                                                               const std::vector<double>& snapshot_times) {
  std::vector<Figure> figs;
  std::ostringstream page;
  fromPageRows(r, verification || closed_loop, snapshot_times, [&](const ClipResult& rows, auto step, int n, auto& t) {
    buildReport(page, robot, rows, rep, "", verification, closed_loop, &figs, t, nullptr, step, n);
  });
  std::vector<std::pair<std::string, std::string>> out;
  for (auto& f : figs) out.emplace_back(f.id, standaloneSvg(f.svg));
  return out;
}

std::string overlayFigure(const std::string& title, const std::string& xlabel, const std::string& ylabel,
                          const std::vector<OverlaySeries>& series) {
  static const char* colors[] = {"#c62828", "#ef6c00", "#1565c0", "#2e7d32", "#6a1b9a", "#00838f", "#555"};
  std::vector<Series> s;
  for (size_t k = 0; k < series.size(); ++k)
    s.push_back({series[k].name, colors[k % 7], series[k].x, series[k].y, series[k].dashed});
  return standaloneSvg(svgPlot(title, xlabel, ylabel, s));
}

std::string htmlIndex(std::vector<IndexEntry> entries, const std::string& title) {
  auto rank = [](const IndexEntry& e) {
    return e.failed ? 0 : e.verdict == Verdict::Infeasible ? 1 : e.verdict == Verdict::FeasibleAfterFiltering ? 2 : 3;
  };
  std::stable_sort(entries.begin(), entries.end(), [&](const IndexEntry& a, const IndexEntry& b) {
    return rank(a) != rank(b) ? rank(a) < rank(b) : a.clip < b.clip;
  });
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" << esc(title) << "</title><style>"
    << kStyle << "</style></head><body>\n<h1>" << esc(title)
    << "</h1>\n<table>\n<tr><th>clip</th><th>verdict</th><th></th></tr>\n";
  for (const auto& e : entries) {
    const std::string v = e.failed ? "failed" : verdictName(e.verdict);
    o << "<tr><td>"
      << (e.report_href.empty() ? esc(e.clip) : "<a href=\"" + esc(e.report_href) + "\">" + esc(e.clip) + "</a>")
      << "</td><td><span class=\"v " << v << "\" data-verdict=\"" << v << "\">"
      << (e.failed ? "Failed" : verdictLabel(e.verdict)) << "</span></td><td>" << esc(e.summary) << "</td></tr>\n";
  }
  o << "</table>\n</body></html>\n";
  return o.str();
}

}  // namespace mrac::formats

// The helpers above, for the other SVG writers of formats/ (svg_common.hpp).
namespace mrac::formats::svg {
std::string escape(const std::string& s) { return esc(s); }
std::string number(double x, int prec) { return num(x, prec); }
double tickStep(double range) { return formats::tickStep(range); }
std::string standalone(const std::string& inline_svg) { return standaloneSvg(inline_svg); }
}  // namespace mrac::formats::svg
