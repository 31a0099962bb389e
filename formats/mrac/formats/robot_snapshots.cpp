#include "mrac/formats/robot_snapshots.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>

#include "mrac/formats/svg_common.hpp"
#include "mrac/kinematics.hpp"

namespace mrac::formats {

namespace {

using svg::number;

// One figure projected on a view plane: u to the right, v up (metres, relative to the panel's
// centre on the ground).
struct Point2 {
  double u = 0, v = 0;
};
struct Segment {
  Point2 a, b;
  bool far = false;  // behind the plane of the figure in this view (the left limbs seen from the right)
};
struct CapsuleStroke {
  Point2 a, b;
  double radius = 0;
  bool far = false;
};
struct TaskPoint {
  std::string landmark, frame;
  Point2 p;
};
struct Figure2 {
  std::vector<Segment> sticks;
  std::vector<CapsuleStroke> capsules;
  std::vector<std::vector<Point2>> soles;
  std::vector<TaskPoint> points;
};

const char* viewName(SnapshotView v) { return v == SnapshotView::Side ? "side" : "front"; }
const char* viewAxes(SnapshotView v) { return v == SnapshotView::Side ? "side (x\u2013z)" : "front (y\u2013z)"; }

// The view plane's horizontal axis in world coordinates (docs in the header).
Vec3 viewAxis(SnapshotView v) { return v == SnapshotView::Side ? Vec3::UnitX() : Vec3::UnitY(); }

// Which side of the robot each body is on, from the standing posture in base coordinates:
// -1 right, +1 left, 0 on the mid-plane.
std::vector<int> bodySides(const Robot& robot) {
  const Model& m = robot.model;
  Data d(m);
  forwardKinematics(m, d, robot.standing_q);
  std::vector<int> side(m.nb, 0);
  const Pose base_inv = d.oMi[0].inverse();
  for (int i = 0; i < m.nb; ++i) {
    const double y = base_inv.act(d.oMi[i].p).y();
    side[i] = y < -0.02 ? -1 : y > 0.02 ? 1 : 0;
  }
  return side;
}

struct Projection {
  Vec3 centre = Vec3::Zero();  // on the ground, between the soles at the first step
  Vec3 axis = Vec3::UnitX();
  Point2 operator()(const Vec3& p) const { return {(p - centre).dot(axis), p.z() - centre.z()}; }
};

// The figure of q in one view.
Figure2 project(const Robot& robot, Data& d, const Eigen::Ref<const VecX>& q, const Projection& P, bool side_view,
                const std::vector<int>& sides, bool capsules) {
  const Model& m = robot.model;
  forwardKinematics(m, d, q);
  Figure2 f;
  // In the side view (from the robot's right) the left half is behind.
  auto far = [&](int body) { return side_view && sides[body] > 0; };
  for (int i = 1; i < m.nb; ++i) f.sticks.push_back({P(d.oMi[m.parent[i]].p), P(d.oMi[i].p), far(i)});
  for (const auto& [landmark, frame] : robot.task_frames) {
    const Vec3 p = framePlacement(m, d, frame).p;
    const int body = m.frames[frame].body;
    if ((p - d.oMi[body].p).norm() > 1e-9) f.sticks.push_back({P(d.oMi[body].p), P(p), far(body)});
    f.points.push_back({landmark, m.frames[frame].name, P(p)});
  }
  for (int s = 0; s < 2; ++s) {
    const ResolvedFoot& foot = robot.feet[s];
    const Pose X = framePlacement(m, d, foot.sole_frame);
    const Vec3 ankle = framePlacement(m, d, foot.ankle_frame).p;
    f.sticks.push_back({P(d.oMi[foot.body].p), P(ankle), far(foot.body)});
    f.sticks.push_back({P(ankle), P(X.p), far(foot.body)});
    std::vector<Point2> sole;
    for (const auto& c : robot.config.feet[s].sole_polygon) sole.push_back(P(X.act(Vec3(c.x(), c.y(), 0.0))));
    f.soles.push_back(std::move(sole));
  }
  if (capsules)
    for (const auto& c : robot.capsules) {
      const Pose& X = d.oMi[c.body];
      f.capsules.push_back({P(X.act(c.p0_B)), P(X.act(c.p1_B)), c.radius, far(c.body)});
    }
  return f;
}

struct Extent {
  double u0 = INFINITY, u1 = -INFINITY, v0 = INFINITY, v1 = -INFINITY;
  void add(const Point2& p, double r = 0) {
    if (!std::isfinite(p.u) || !std::isfinite(p.v)) return;  // a non-finite q: drawn nowhere, sized by the rest
    u0 = std::min(u0, p.u - r), u1 = std::max(u1, p.u + r);
    v0 = std::min(v0, p.v - r), v1 = std::max(v1, p.v + r);
  }
  void add(const Figure2& f) {
    for (const auto& s : f.sticks) add(s.a), add(s.b);
    for (const auto& c : f.capsules) add(c.a, c.radius), add(c.b, c.radius);
    for (const auto& s : f.soles)
      for (const auto& p : s) add(p);
  }
};

}  // namespace

int nearestRecordedStep(const ClipResult& r, double t) {
  const int n = r.steps();
  if (n == 0) throw SnapshotError("no recorded steps to draw");
  const double t_first = r.time(0, 0), t_last = r.time(n - 1, 0);
  const double half = n > 1 ? 0.5 * (t_last - t_first) / (n - 1) : 0.0;
  if (!std::isfinite(t) || t < t_first - half - 1e-9 || t > t_last + half + 1e-9)
    throw SnapshotError("snapshot time " + number(t, 3) + " s is outside the clip (" + number(t_first, 3) + " to " +
                        number(t_last, 3) + " s)");
  const auto begin = r.time.data.begin(), end = r.time.data.end();  // one column: the times, increasing
  const auto it = std::lower_bound(begin, end, t);
  int k = static_cast<int>(it - begin);
  if (k >= n) return n - 1;
  if (k > 0 && t - r.time(k - 1, 0) <= r.time(k, 0) - t) --k;
  return k;
}

namespace {
int nearestStep(const ClipResult& r, double t) { return nearestRecordedStep(r, t); }

// The filter moved the torso at some step: each snapshot then says by how much.
bool modifiedLabels(const ClipResult& r) {
  for (int i = 0; i < r.delta.rows(); ++i)
    if (r.delta(i, 3) != 0 || r.delta(i, 4) != 0) return r.delta.rows() == r.steps();
  return false;
}

Eigen::Map<const VecX> row(const Table& t, int k) {
  return Eigen::Map<const VecX>(t.data.data() + static_cast<size_t>(k) * t.cols, t.cols);
}

std::string pathOf(const std::vector<Segment>& sticks, bool far, const std::function<double(double)>& X,
                   const std::function<double(double)>& Y) {
  std::ostringstream o;
  std::string last;  // where the pen is: a limb (depth-first bodies) is one chain of L
  for (const auto& s : sticks) {
    if (s.far != far) continue;
    const std::string a = number(X(s.a.u), 1) + "," + number(Y(s.a.v), 1),
                      b = number(X(s.b.u), 1) + "," + number(Y(s.b.v), 1);
    if (a != last) o << "M" << a;
    o << "L" << b;
    last = b;
  }
  return o.str();
}

}  // namespace

void SnapshotSpan::add(double t, bool has_delta, double dx, double dy, bool has_mode, double mode) {
  const int i = rows_++;
  bool largest = false;
  if (has_delta) {
    const double s = std::hypot(dx, dy);
    if (s > best_) {
      best_ = s, k_max_ = i, largest = true;
      t_ks_ = prev_nonzero_ ? run_start_t_ : t;  // back over the rows before it that modify or synchronise
      t_ke_ = t;
      extending_ = has_mode;  // forward over those after it
    }
  }
  if (!largest && extending_) {
    if (has_mode && mode != 0)
      t_ke_ = t;
    else
      extending_ = false;
  }
  const bool nonzero = has_mode && mode != 0;
  if (nonzero && !prev_nonzero_) run_start_t_ = t;
  prev_nonzero_ = nonzero;
}

std::vector<double> SnapshotSpan::times(const ClipResult& r, int count) const {
  const int n = r.steps();
  if (n == 0 || count < 1) return {};
  const double t_first = r.time(0, 0), t_last = r.time(n - 1, 0);
  double t0 = std::clamp(t_first + r.lead_in, t_first, t_last), t1 = t_last;
  if (k_max_ >= 0 && best_ > 1e-9) {  // the episode around the largest shift, padded
    const double pad = std::max(0.25, 0.1 * (t_ke_ - t_ks_));
    t0 = std::max(t_first, t_ks_ - pad);
    t1 = std::min(t_last, t_ke_ + pad);
  }
  std::vector<double> times;
  for (int i = 0; i < count; ++i) {
    const double t = count == 1 ? 0.5 * (t0 + t1) : t0 + (t1 - t0) * i / (count - 1);
    times.push_back(r.time(nearestStep(r, t), 0));
  }
  times.erase(std::unique(times.begin(), times.end()), times.end());
  return times;
}

std::vector<double> defaultSnapshotTimes(const ClipResult& r, int count) {
  const int n = r.steps();
  if (n == 0 || count < 1) return {};
  SnapshotSpan span;
  const bool has_mode = r.mode.rows() == n;
  for (int i = 0; i < n; ++i) {
    const bool has_delta = i < r.delta.rows();
    span.add(r.time(i, 0), has_delta, has_delta ? r.delta(i, 3) : 0.0, has_delta ? r.delta(i, 4) : 0.0, has_mode,
             has_mode ? r.mode(i, 0) : 0.0);
  }
  return span.times(r, count);
}

std::vector<double> parseSnapshotTimes(const std::string& spec, int max_count, const std::string& why) {
  // The spec in a message: a list of thousands of times is cut.
  const std::string shown =
      spec.size() > 60 ? spec.substr(0, 40) + "...(" + std::to_string(spec.size()) + " characters)" : spec;
  auto number_of = [&](const std::string& s) {
    size_t used = 0;
    double x = NAN;
    try {
      x = std::stod(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    while (used < s.size() && s[used] == ' ') ++used;
    if (s.empty() || used != s.size() || !std::isfinite(x))
      throw SnapshotError("snapshot times \"" + shown + "\": \"" + s +
                          "\" is not a number (expected T1,T2,... or T0:T1:N)");
    return x;
  };
  auto split = [](const std::string& s, char sep) {
    std::vector<std::string> parts;
    size_t start = 0;
    for (size_t i = 0; i <= s.size(); ++i)
      if (i == s.size() || s[i] == sep) parts.push_back(s.substr(start, i - start)), start = i + 1;
    return parts;
  };
  const std::string max = std::to_string(max_count), because = why.empty() ? std::string() : ": " + why;
  std::vector<double> times;
  if (spec.find(':') != std::string::npos) {
    const std::vector<std::string> p = split(spec, ':');
    if (p.size() != 3) throw SnapshotError("snapshot window \"" + shown + "\": expected T0:T1:N");
    const double t0 = number_of(p[0]), t1 = number_of(p[1]), nd = number_of(p[2]);
    if (nd < 1 || nd != std::floor(nd))
      throw SnapshotError("snapshot window \"" + shown + "\": N must be a whole number from 1 to " + max);
    std::ostringstream n_text;
    n_text << nd;  // 6 significant digits: 1e+300, not 301 of them
    if (nd > max_count)
      throw SnapshotError("snapshot window \"" + shown + "\": N = " + n_text.str() + " is above " + max + because +
                          " (accepted: 1 to " + max + ")");
    if (t1 < t0) throw SnapshotError("snapshot window \"" + shown + "\": T1 is before T0");
    const int n = static_cast<int>(nd);
    for (int i = 0; i < n; ++i) times.push_back(n == 1 ? t0 : t0 + (t1 - t0) * i / (n - 1));
  } else {
    const size_t count = static_cast<size_t>(std::count(spec.begin(), spec.end(), ',')) + 1;  // before any is parsed
    if (count > static_cast<size_t>(max_count))
      throw SnapshotError("snapshot times \"" + shown + "\": " + std::to_string(count) + " times, above " + max +
                          because + " (accepted: 1 to " + max + ")");
    for (const auto& s : split(spec, ',')) times.push_back(number_of(s));
  }
  return times;
}

void checkSnapshotTimes(const ClipResult& r, const std::vector<double>& times) {
  if (r.steps() == 0 && !times.empty()) throw SnapshotError("no recorded steps to draw");
  for (double t : times) nearestStep(r, t);
}

std::string robotSnapshotsSvg(const Robot& robot, const ClipResult& r, const SnapshotOptions& options) {
  const Model& m = robot.model;
  const int n = r.steps();
  if (n == 0) throw SnapshotError("no recorded steps to draw");
  if (r.q.cols != m.nq || r.q.rows() != n)
    throw std::invalid_argument("snapshots: q has " + std::to_string(r.q.cols) +
                                " columns, the robot nq = " + std::to_string(m.nq));
  const std::vector<double> times = options.times.empty() ? defaultSnapshotTimes(r) : options.times;
  std::vector<int> steps;
  for (double t : times) steps.push_back(nearestStep(r, t));
  const bool with_reference = options.reference && r.reference_q.rows() == n && r.reference_q.cols == m.nq;

  // The panel centre and the ground: between the soles at the first step.
  Data d(m);
  forwardKinematics(m, d, row(r.q, 0));
  const Vec3 centre =
      0.5 * (framePlacement(m, d, robot.feet[0].sole_frame).p + framePlacement(m, d, robot.feet[1].sole_frame).p);
  const std::vector<int> sides = bodySides(robot);

  // Every figure, then one scale for all.
  const size_t nv = options.views.size(), nt = steps.size();
  std::vector<std::vector<Figure2>> out(nv), ref(nv);  // [view][time]
  std::vector<Extent> ext(nv);
  for (size_t v = 0; v < nv; ++v) {
    const Projection P{centre, viewAxis(options.views[v])};
    const bool side_view = options.views[v] == SnapshotView::Side;
    for (int k : steps) {
      out[v].push_back(project(robot, d, row(r.q, k), P, side_view, sides, options.capsules));
      ext[v].add(out[v].back());
      if (with_reference) {
        ref[v].push_back(project(robot, d, row(r.reference_q, k), P, side_view, sides, false));
        ext[v].add(ref[v].back());
      }
    }
    ext[v].v0 = std::min(ext[v].v0, 0.0);
  }
  double tallest = 0, widest = 0;
  for (auto& e : ext) {
    if (!(e.u1 >= e.u0)) e.u0 = e.u1 = 0, e.v1 = std::max(e.v1, 0.0);  // nothing finite in this view
    tallest = std::max(tallest, e.v1 - e.v0), widest = std::max(widest, e.u1 - e.u0);
  }
  if (!(tallest > 0)) tallest = 1;
  const double s = options.pixels_per_metre > 0 ? options.pixels_per_metre : 230.0 / tallest;  // px per metre

  // Layout: title and legend, then one row per view (label on the left), the scale bar below.
  const double L = 78, R = 12, top = 44, pad = 10, label_h = modifiedLabels(r) ? 34 : 22;
  const double panel_w = std::max(90.0, widest * s + pad);
  const double W = L + nt * panel_w + R;
  std::vector<double> row_top(nv), row_ground(nv);
  double y = top;
  for (size_t v = 0; v < nv; ++v) {
    row_top[v] = y;
    row_ground[v] = y + pad + ext[v].v1 * s;
    y = row_ground[v] - ext[v].v0 * s + 4 + label_h;
  }
  const double H = y + 34;

  std::ostringstream o;
  o << "<svg class=\"plot\" id=\"snapshots\" xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 " << number(W, 0) << " "
    << number(H, 0) << "\" width=\"" << number(W, 0) << "\" height=\"" << number(H, 0)
    << "\" style=\"max-width:100%;height:auto\" role=\"img\" aria-label=\"robot snapshots\">\n";
  o << "<text x=\"" << L << "\" y=\"18\" class=\"t\">robot snapshots: filtered output"
    << (with_reference ? " over the unfiltered reference" : "") << "</text>\n";
  o << "<g class=\"leg\"><rect x=\"" << L << "\" y=\"27\" width=\"14\" height=\"3\" fill=\"#1565c0\"/><text x=\""
    << L + 18 << "\" y=\"32\">filtered output</text>";
  if (with_reference)
    o << "<rect x=\"" << L + 120 << "\" y=\"27\" width=\"14\" height=\"3\" fill=\"#f5a25d\"/><text x=\"" << L + 138
      << "\" y=\"32\">reference (IK, unfiltered)</text>";
  o << "</g>\n";

  for (size_t v = 0; v < nv; ++v) {
    const double yg = row_ground[v];
    const double mid = row_top[v] + 0.5 * (yg - row_top[v]);
    o << "<text x=\"16\" y=\"" << number(mid, 1) << "\" class=\"lab\" text-anchor=\"middle\" transform=\"rotate(-90 16 "
      << number(mid, 1) << ")\">" << svg::escape(viewAxes(options.views[v])) << "</text>\n";
    for (size_t c = 0; c < nt; ++c) {
      const double cx = L + (c + 0.5) * panel_w;  // the middle of what this row draws, not the feet
      const double u_mid = 0.5 * (ext[v].u0 + ext[v].u1);
      const std::function<double(double)> X = [&](double u) { return cx + (u - u_mid) * s; };
      const std::function<double(double)> Y = [&](double vv) { return yg - vv * s; };
      const double t = r.time(steps[c], 0);
      o << "<line class=\"ground\" x1=\"" << number(cx - 0.5 * panel_w + 4, 1) << "\" x2=\""
        << number(cx + 0.5 * panel_w - 4, 1) << "\" y1=\"" << number(yg, 1) << "\" y2=\"" << number(yg, 1)
        << "\" stroke=\"#888\" stroke-width=\"1\"/>\n";
      // The output's capsules under both figures, so that the reference's sticks show through.
      auto capsules = [&](const Figure2& f) {
        if (f.capsules.empty()) return;
        o << "<g class=\"capsules\" stroke=\"#90caf9\" stroke-linecap=\"round\">";
        for (bool far : {true, false}) {
          o << "<g stroke-opacity=\"" << (far ? "0.25" : "0.4") << "\">";
          for (const auto& cap : f.capsules)
            if (cap.far == far)
              o << "<line x1=\"" << number(X(cap.a.u), 1) << "\" y1=\"" << number(Y(cap.a.v), 1) << "\" x2=\""
                << number(X(cap.b.u), 1) << "\" y2=\"" << number(Y(cap.b.v), 1) << "\" stroke-width=\""
                << number(2 * cap.radius * s, 1) << "\"/>";
          o << "</g>";
        }
        o << "</g>\n";
      };
      auto figure = [&](const Figure2& f, bool is_out) {
        o << "<g class=\"snapshot\" data-view=\"" << viewName(options.views[v]) << "\" data-t=\"" << number(t, 4)
          << "\" data-which=\"" << (is_out ? "output" : "reference") << "\">";
        const char* color = is_out ? "#1565c0" : "#f5a25d";
        o << "<g class=\"soles\" fill=\"" << color << "\" fill-opacity=\"0.35\" stroke=\"" << color
          << "\" stroke-width=\"1.5\">";
        for (const auto& sole : f.soles) {
          o << "<polygon points=\"";
          for (const auto& p : sole) o << number(X(p.u), 1) << "," << number(Y(p.v), 1) << " ";
          o << "\"/>";
        }
        o << "</g>";
        const double w = is_out ? 2.2 : 2.0;
        for (bool far : {true, false}) {
          const std::string d_attr = pathOf(f.sticks, far, X, Y);
          if (d_attr.empty()) continue;
          o << "<path d=\"" << d_attr << "\" fill=\"none\" stroke=\"" << color << "\" stroke-width=\"" << w
            << "\" stroke-linecap=\"round\" stroke-linejoin=\"round\"" << (far ? " stroke-opacity=\"0.5\"" : "")
            << "/>";
        }
        o << "<g class=\"points\" fill=\"" << color << "\" stroke=\"" << color << "\" stroke-width=\"1.5\">";
        for (const auto& p : f.points)
          o << "<circle data-landmark=\"" << svg::escape(p.landmark) << "\" data-frame=\"" << svg::escape(p.frame)
            << "\" cx=\"" << number(X(p.p.u), 1) << "\" cy=\"" << number(Y(p.p.v), 1) << "\" r=\""
            << (p.landmark == "head" ? "5\" fill=\"#fff" : "2.5") << "\"/>";
        o << "</g>";
        o << "</g>\n";
      };
      capsules(out[v][c]);
      if (with_reference) figure(ref[v][c], false);
      figure(out[v][c], true);
      o << "<text x=\"" << number(cx, 1) << "\" y=\"" << number(yg - ext[v].v0 * s + 16, 1)
        << "\" class=\"tick\" text-anchor=\"middle\">t = " << number(t, 2) << " s</text>\n";
      if (modifiedLabels(r))
        o << "<text x=\"" << number(cx, 1) << "\" y=\"" << number(yg - ext[v].v0 * s + 29, 1)
          << "\" class=\"tick\" text-anchor=\"middle\">torso \u0394 "
          << number(100 * std::hypot(r.delta(steps[c], 3), r.delta(steps[c], 4)), 2) << " cm</text>\n";
    }
  }
  // The scale bar: a round length near 40 % of the tallest figure.
  const double bar = svg::tickStep(2 * tallest), yb = H - 18;
  o << "<line class=\"scalebar\" data-metres=\"" << number(bar, 3) << "\" x1=\"" << L << "\" x2=\""
    << number(L + bar * s, 2) << "\" y1=\"" << number(yb, 1) << "\" y2=\"" << number(yb, 1)
    << "\" stroke=\"#222\" stroke-width=\"3\"/>";
  o << "<text x=\"" << number(L + bar * s + 6, 1) << "\" y=\"" << number(yb + 4, 1) << "\" class=\"tick\">"
    << number(bar, bar < 0.1 ? 2 : 1) << " m (same scale in every snapshot; world axes, z up)</text>\n";
  o << "</svg>\n";
  return o.str();
}

}  // namespace mrac::formats
