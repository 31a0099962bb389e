#include "mrac/formats/html_report.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "mrac/formats/robot_snapshots.hpp"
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

std::string num(double x, int prec = 3) {
  std::ostringstream os;
  os.precision(prec);
  os << std::fixed << x;
  return os.str();
}

struct Series {
  std::string name, color;
  std::vector<double> x, y;
  bool dashed = false;
};

// "Nice" tick step for a range.
double tickStep(double range) {
  const double raw = range / 5.0;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * mag;
}

// A line plot as inline SVG. equal_axes keeps metres square (top views).
std::string svgPlot(const std::string& title, const std::string& xlabel, const std::string& ylabel,
                    const std::vector<Series>& series, bool equal_axes = false,
                    const std::vector<std::vector<std::pair<double, double>>>& polygons = {}) {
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
  if (!std::isfinite(x0)) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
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
  std::ostringstream o;
  o << "<svg class=\"plot\" xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 " << W << " " << H << "\" width=\"" << W
    << "\" height=\"" << H << "\" role=\"img\" aria-label=\"" << esc(title) << "\">\n";
  o << "<text x=\"" << L << "\" y=\"18\" class=\"t\">" << esc(title) << "</text>\n";
  o << "<rect x=\"" << L << "\" y=\"" << Tm << "\" width=\"" << pw << "\" height=\"" << ph << "\" class=\"frame\"/>\n";
  const double sx = tickStep(x1 - x0), sy = tickStep(y1 - y0);
  for (double t = std::ceil(x0 / sx) * sx; t <= x1; t += sx)
    o << "<line x1=\"" << X(t) << "\" x2=\"" << X(t) << "\" y1=\"" << Tm << "\" y2=\"" << Tm + ph << "\" class=\"grid\"/><text x=\""
      << X(t) << "\" y=\"" << Tm + ph + 16 << "\" class=\"tick\" text-anchor=\"middle\">" << num(std::abs(t) < 1e-12 ? 0 : t, sx < 0.01 ? 3 : 2)
      << "</text>\n";
  for (double t = std::ceil(y0 / sy) * sy; t <= y1; t += sy)
    o << "<line x1=\"" << L << "\" x2=\"" << L + pw << "\" y1=\"" << Y(t) << "\" y2=\"" << Y(t) << "\" class=\"grid\"/><text x=\""
      << L - 6 << "\" y=\"" << Y(t) + 4 << "\" class=\"tick\" text-anchor=\"end\">" << num(std::abs(t) < 1e-12 ? 0 : t, sy < 0.01 ? 3 : 2)
      << "</text>\n";
  o << "<text x=\"" << L + pw / 2 << "\" y=\"" << H - 6 << "\" class=\"lab\" text-anchor=\"middle\">" << esc(xlabel) << "</text>\n";
  o << "<text x=\"14\" y=\"" << Tm + ph / 2 << "\" class=\"lab\" text-anchor=\"middle\" transform=\"rotate(-90 14 " << Tm + ph / 2
    << ")\">" << esc(ylabel) << "</text>\n";
  for (size_t k = 0; k < polygons.size(); ++k) {
    o << "<polygon class=\"" << (k == 0 ? "support" : "shrunk") << "\" points=\"";
    for (const auto& [px, py] : polygons[k]) o << X(px) << "," << Y(py) << " ";
    o << "\"/>\n";
  }
  double lx = L + 8;
  for (const auto& s : series) {
    // Decimate to at most ~1500 points per series.
    const size_t n = s.x.size(), stride = std::max<size_t>(1, n / 1500);
    o << "<polyline fill=\"none\" stroke=\"" << s.color << "\" stroke-width=\"1.4\"" << (s.dashed ? " stroke-dasharray=\"5,3\"" : "")
      << " points=\"";
    for (size_t i = 0; i < n; i += stride)
      if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) o << num(X(s.x[i]), 1) << "," << num(Y(s.y[i]), 1) << " ";
    o << "\"/>\n";
    o << "<rect x=\"" << lx << "\" y=\"" << Tm + 6 << "\" width=\"12\" height=\"3\" fill=\"" << s.color << "\"/><text x=\"" << lx + 16
      << "\" y=\"" << Tm + 11 << "\" class=\"leg\">" << esc(s.name) << "</text>\n";
    lx += 24 + 7.0 * s.name.size();
  }
  o << "</svg>\n";
  return o.str();
}

std::vector<double> column(const Table& t, int c) {
  std::vector<double> v(t.rows());
  for (int i = 0; i < t.rows(); ++i) v[i] = t(i, c);
  return v;
}

std::vector<std::pair<double, double>> polygonRow(const Table& t, const Table& n, int row) {
  std::vector<std::pair<double, double>> p;
  for (int k = 0; k < static_cast<int>(n(row, 0)); ++k) p.emplace_back(t(row, 2 * k), t(row, 2 * k + 1));
  return p;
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
.bar{fill:#1565c0}.bar.hot{fill:#c62828}
.sim-stands{background:#2e7d32}.sim-tips{background:#ef6c00}.sim-slides{background:#ef6c00}.sim-falls{background:#c62828})";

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
void verificationSection(std::ostringstream& o, const ClipResult& r, const verify::Verification& v, Fig&& fig) {
  o << "<h2 id=\"verify\">Simulated in MuJoCo " << esc(v.simulator) << "</h2>\n";
  auto verdicts = [&](const char* what, const verify::ReplayResult& rr, const verify::CopAgreement& a) {
    o << "<p>" << what << ": <span class=\"v sim-" << verify::replayVerdictName(rr.verdict) << "\" id=\"verify-" << what
      << "\">" << verify::replayVerdictName(rr.verdict) << "</span> (simulated CoP vs ZMP: median " << num(100 * a.median, 2)
      << " cm, 95th percentile " << num(100 * a.p95, 2) << " cm)</p>\n<ul>\n";
    for (const auto& why : rr.reasons) o << "<li>" << esc(why) << "</li>\n";
    o << "</ul>\n";
  };
  verdicts("filtered", v.filtered, v.filtered_agreement);
  if (v.has_reference) verdicts("reference", v.reference, v.reference_agreement);
  o << "<div class=\"grid2\">\n";
  auto plots = [&](const std::string& id, const char* what, const verify::ReplayResult& rr, const Table& zmp) {
    const std::vector<double> ts = column(rr.series.time, 0), tz = column(r.time, 0);
    for (int c = 0; c < 2; ++c)
      o << fig(id + (c ? "_y" : "_x"),
               svgPlot(std::string(what) + ": simulated CoP vs ZMP " + (c ? "y" : "x"), "time (s)", c ? "y (m)" : "x (m)",
                       {{"mrac ZMP", "#1565c0", tz, column(zmp, c), true},
                        {"MuJoCo CoP", "#2e7d32", ts, column(rr.series.cop, c)}}));
  };
  plots("sim_filtered_cop", "filtered", v.filtered, r.zmp_output);
  if (v.has_reference) plots("sim_reference_cop", "reference", v.reference, r.zmp_reference);
  {
    std::vector<Series> slip;
    const std::vector<double> ts = column(v.filtered.series.time, 0);
    slip.push_back({"filtered right", "#6a1b9a", ts, column(v.filtered.series.slip[0], 0)});
    slip.push_back({"filtered left", "#00838f", ts, column(v.filtered.series.slip[1], 0)});
    if (v.has_reference) {
      const std::vector<double> tr = column(v.reference.series.time, 0);
      slip.push_back({"reference right", "#ba68c8", tr, column(v.reference.series.slip[0], 0), true});
      slip.push_back({"reference left", "#4dd0e1", tr, column(v.reference.series.slip[1], 0), true});
    }
    o << fig("sim_slip", svgPlot("simulated foot slip", "time (s)", "slip (m)", slip));
    std::vector<Series> tilt{{"filtered", "#1565c0", ts, column(v.filtered.series.base_error, 0)}};
    if (v.has_reference)
      tilt.push_back({"reference", "#ef6c00", column(v.reference.series.time, 0), column(v.reference.series.base_error, 0), true});
    o << fig("sim_pelvis_error", svgPlot("simulated pelvis orientation error", "time (s)", "error (rad)", tilt));
  }
  o << "</div>\n";
}

}  // namespace

// The page; every plot is also handed to `figures` (id, SVG) when given.
static std::string buildReport(const Robot& robot, const ClipResult& r, const FeasibilityReport& rep, const std::string& clip,
                        const verify::Verification* ver, std::vector<Figure>* figures,
                        const std::vector<double>& snapshot_times = {}) {
  const std::vector<double> t = column(r.time, 0);
  std::ostringstream o;
  auto fig = [&](const std::string& id, const std::string& svg) {
    if (figures) figures->push_back({id, svg});
    return svg;
  };
  o << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>mrac report: " << esc(clip)
    << "</title><style>" << kStyle << "</style></head><body>\n";
  o << "<h1>" << esc(clip) << "</h1>\n<p>robot <b>" << esc(robot.model.name) << "</b>, " << rep.steps << " steps at "
    << num(rep.rate, 0) << " Hz (" << num(rep.duration, 2) << " s), mrac " << MRAC_VERSION << "</p>\n";
  o << "<p><span class=\"v " << verdictName(rep.verdict) << "\" id=\"verdict\">" << verdictName(rep.verdict) << "</span></p>\n<ul>\n";
  for (const auto& why : rep.reasons) o << "<li>" << esc(why) << "</li>\n";
  o << "</ul>\n";
  if (!rep.tasks.empty()) o << "<p class=\"tasks\">Task mode <b>" << esc(rep.tasks) << "</b>: " << esc(rep.tasks_reason) << ".</p>\n";
  o << "<h2>Summary</h2>\n<table>\n";
  auto row = [&](const std::string& k, const std::string& v) { o << "<tr><td>" << esc(k) << "</td><td class=\"n\">" << v << "</td></tr>\n"; };
  row("reference ZMP outside the shrunk support", num(rep.reference_time_outside, 3) + " s");
  row("largest reference excursion", num(100 * rep.reference_max_excursion, 2) + " cm");
  row("filtered ZMP margin (smallest)", num(100 * rep.output_min_margin, 2) + " cm");
  row("time in modification", num(rep.modified_time, 3) + " s");
  row("largest torso modification", num(100 * rep.max_torso_shift, 2) + " cm, " + num(rep.max_torso_rotation * 180 / M_PI, 2) + " deg");
  row("longest synchronisation", num(rep.longest_synchronisation, 3) + " s");
  row("flight", num(rep.flight_time, 3) + " s");
  row("peak joint position / velocity / torque use", num(100 * rep.peak.position, 0) + " / " + num(100 * rep.peak.velocity, 0) + " / " +
                                                          num(100 * rep.peak.torque, 0) + " % (torque peak: " + esc(rep.peak.name) + ")");
  row("friction use right / left", num(rep.friction_use[0], 3) + " / " + num(rep.friction_use[1], 3));
  row("max yaw moment right / left", num(rep.max_yaw_moment[0], 2) + " / " + num(rep.max_yaw_moment[1], 2) + " N m");
  row("torso residual f_t (max)", num(rep.max_f_t, 9));
  if (rep.ik_available) {
    row("IK hand error median right / left", num(100 * rep.ik_hand_error_median[0], 2) + " / " + num(100 * rep.ik_hand_error_median[1], 2) + " cm");
    row("IK hand error 95th percentile right / left", num(100 * rep.ik_hand_error_p95[0], 2) + " / " + num(100 * rep.ik_hand_error_p95[1], 2) + " cm");
    row("self-collision clearance (min)", num(100 * rep.ik_min_capsule_distance, 2) + " cm (margin " + num(100 * rep.collision_margin, 1) + " cm)");
    row("IK steps not converged / torso limited", std::to_string(rep.ik_not_converged) + " / " + std::to_string(rep.ik_torso_limited));
  }
  o << "</table>\n";

  o << "<h2>ZMP</h2>\n<div class=\"grid2\">\n";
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
    o << fig("zmp_x", svgPlot("ZMP x (fore/aft) over time", "time (s)", "x (m)",
                 {{"reference", "#ef6c00", t, column(r.zmp_reference, 0), true}, {"filtered", "#1565c0", t, column(r.zmp_output, 0)}}));
    o << fig("zmp_y", svgPlot("ZMP y (lateral) over time", "time (s)", "y (m)",
                 {{"reference", "#ef6c00", t, column(r.zmp_reference, 1), true}, {"filtered", "#1565c0", t, column(r.zmp_output, 1)}}));
  }
  o << "</div>\n<h2>Torso: desired vs modified</h2>\n<div class=\"grid2\">\n";
  o << fig("torso_x", svgPlot("torso fore/aft position", "time (s)", "x (m)",
               {{"desired", "#555", t, column(r.torso_desired, 0)}, {"modified", "#c62828", t, column(r.torso_modified, 0), true}}));
  o << fig("torso_y", svgPlot("torso lateral position", "time (s)", "y (m)",
               {{"desired", "#555", t, column(r.torso_desired, 1)}, {"modified", "#c62828", t, column(r.torso_modified, 1), true}}));
  o << "</div>\n<h2>Snapshots (the robot drawn from the recorded q)</h2>\n";
  if (r.steps() > 0) {
    SnapshotOptions so;
    so.times = snapshot_times;
    o << fig("snapshots", robotSnapshotsSvg(robot, r, so));
  }
  o << "<h2>Feet</h2>\n<div class=\"grid2\">\n";
  o << fig("foot_zmp_x", svgPlot("foot ZMPs x", "time (s)", "x (m)",
               {{"right", "#6a1b9a", t, column(r.foot_zmp[0], 0)}, {"left", "#00838f", t, column(r.foot_zmp[1], 0)}}));
  o << fig("foot_zmp_y", svgPlot("foot ZMPs y", "time (s)", "y (m)",
               {{"right", "#6a1b9a", t, column(r.foot_zmp[0], 1)}, {"left", "#00838f", t, column(r.foot_zmp[1], 1)}}));
  o << fig("foot_forces", svgPlot("foot forces", "time (s)", "force (N)",
               {{"right fz", "#6a1b9a", t, column(r.foot_force[0], 2)},
                {"left fz", "#00838f", t, column(r.foot_force[1], 2)},
                {"right fx", "#ba68c8", t, column(r.foot_force[0], 0), true},
                {"left fx", "#4dd0e1", t, column(r.foot_force[1], 0), true}}));
  o << "</div>\n";
  if (ver) verificationSection(o, r, *ver, fig);
  o << "<h2>Joint limit use (peak fraction)</h2>\n";
  {
    const int n = static_cast<int>(rep.joints.size());
    const double bw = 640, rowh = 16, lw = 150, H = 24 + rowh * n;
    o << "<svg class=\"plot\" xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 " << bw << " " << H << "\" width=\"" << bw
      << "\" height=\"" << H << "\" role=\"img\" aria-label=\"joint torque use\">\n<text x=\"4\" y=\"16\" class=\"t\">torque use per joint (1 = limit)</text>\n";
    const double full = bw - lw - 60;
    for (int j = 0; j < n; ++j) {
      const double u = rep.joints[j].torque, y = 22 + rowh * j;
      o << "<text x=\"" << lw - 6 << "\" y=\"" << y + 11 << "\" class=\"tick\" text-anchor=\"end\">" << esc(rep.joints[j].name) << "</text>";
      o << "<rect class=\"bar" << (u > 1 ? " hot" : "") << "\" x=\"" << lw << "\" y=\"" << y + 2 << "\" width=\"" << std::min(1.2, u) / 1.2 * full
        << "\" height=\"" << rowh - 4 << "\"/>";
      o << "<text x=\"" << lw + std::min(1.2, u) / 1.2 * full + 4 << "\" y=\"" << y + 11 << "\" class=\"tick\">" << num(u, 2) << "</text>\n";
    }
    o << "<line x1=\"" << lw + full / 1.2 << "\" x2=\"" << lw + full / 1.2 << "\" y1=\"20\" y2=\"" << H << "\" stroke=\"#c62828\"/>\n</svg>\n";
  }
  o << "<table><tr><th>joint</th><th>position</th><th>velocity</th><th>torque</th></tr>\n";
  for (const auto& u : rep.joints)
    o << "<tr><td>" << esc(u.name) << "</td><td class=\"n\">" << num(u.position, 2) << "</td><td class=\"n\">" << num(u.velocity, 2)
      << "</td><td class=\"n\">" << num(u.torque, 2) << "</td></tr>\n";
  o << "</table>\n</body></html>\n";
  return o.str();
}

std::string htmlReport(const Robot& robot, const ClipResult& r, const FeasibilityReport& rep, const std::string& clip,
                       const verify::Verification* verification) {
  return buildReport(robot, r, rep, clip, verification, nullptr);
}

std::string htmlReport(const Robot& robot, const ClipResult& r, const FeasibilityReport& rep, const std::string& clip,
                       const verify::Verification* verification, const std::vector<double>& snapshot_times) {
  return buildReport(robot, r, rep, clip, verification, nullptr, snapshot_times);
}

std::vector<std::pair<std::string, std::string>> reportFigures(const Robot& robot, const ClipResult& r,
                                                               const FeasibilityReport& rep,
                                                               const verify::Verification* verification,
                                                               const std::vector<double>& snapshot_times) {
  std::vector<Figure> figs;
  buildReport(robot, r, rep, "", verification, &figs, snapshot_times);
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
  auto rank = [](const IndexEntry& e) { return e.failed ? 0 : e.verdict == Verdict::Infeasible ? 1 : e.verdict == Verdict::FeasibleAfterFiltering ? 2 : 3; };
  std::stable_sort(entries.begin(), entries.end(), [&](const IndexEntry& a, const IndexEntry& b) {
    return rank(a) != rank(b) ? rank(a) < rank(b) : a.clip < b.clip;
  });
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" << esc(title) << "</title><style>" << kStyle
    << "</style></head><body>\n<h1>" << esc(title) << "</h1>\n<table>\n<tr><th>clip</th><th>verdict</th><th></th></tr>\n";
  for (const auto& e : entries) {
    const std::string v = e.failed ? "failed" : verdictName(e.verdict);
    o << "<tr><td>" << (e.report_href.empty() ? esc(e.clip) : "<a href=\"" + esc(e.report_href) + "\">" + esc(e.clip) + "</a>")
      << "</td><td><span class=\"v " << v << "\">" << v << "</span></td><td>" << esc(e.summary) << "</td></tr>\n";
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
