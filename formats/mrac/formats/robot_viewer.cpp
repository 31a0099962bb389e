#include "mrac/formats/robot_viewer.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "mrac/formats/svg_common.hpp"
#include "mrac/kinematics.hpp"

namespace mrac::formats {

const char* const kReportCsp =
    "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; style-src 'unsafe-inline'; "
    "script-src 'unsafe-inline'; img-src data:\">";

namespace {

long mm(double x) { return std::isfinite(x) ? std::lround(x * 1000.0) : 0; }

// Whole millimetres, each value as its difference to the same value of the frame before (`width`
// values a frame): "[v0, v1, ...]".
void deltas(std::ostream& o, const std::vector<long>& v, size_t width) {
  o << '[';
  for (size_t k = 0; k < v.size(); ++k) {
    if (k) o << ',';
    o << (k >= width ? v[k] - v[k - width] : v[k]);
  }
  o << ']';
}

// The script: decodes the data, draws frame k (perspective, orbit camera: drag to turn), play / pause,
// the slider, #t=SECONDS. No fetch, no timers but requestAnimationFrame while playing.
const char* kScript = R"JS(
(function () {
  var D = JSON.parse(document.getElementById('viewer_data').textContent);
  function undelta(a, w) { var o = new Float64Array(a.length); for (var i = 0; i < a.length; ++i) o[i] = (i >= w ? o[i - w] : 0) + a[i] / 1000; return o; }
  var R = undelta(D.robot, 3 * D.points), Z = undelta(D.zmp, 2), ZR = undelta(D.zmp_reference, 2);
  var A = D.actor ? undelta(D.actor.p, 3 * D.actor.count) : null;
  var c = document.getElementById('viewer_canvas'), g = c.getContext('2d');
  var slider = document.getElementById('viewer_slider'), play = document.getElementById('viewer_play');
  var label = document.getElementById('viewer_time');
  var W = c.width, H = c.height, cx = D.centre[0], cy = D.centre[1] + (A ? D.actor.offset / 2 : 0), cz = D.height * 0.45;
  var az = -0.95, el = 0.3, dist = 2.1 * Math.max(D.height, 0.5) + (A ? D.actor.offset : 0), focal = 0.95 * H;
  var k = 0, playing = false, last = 0, acc = 0, labels = true;
  function project(x, y, z) {
    var ca = Math.cos(az), sa = Math.sin(az), ce = Math.cos(el), se = Math.sin(el);
    var dx = x - cx, dy = y - cy, dz = z - cz;
    var X = -sa * dx + ca * dy, Y = -se * ca * dx - se * sa * dy + ce * dz, depth = dist - (ce * ca * dx + ce * sa * dy + se * dz);
    depth = Math.max(depth, 0.1);
    return [W / 2 + focal * X / depth, H / 2 - focal * Y / depth];
  }
  function line(p, q) { var a = project(p[0], p[1], p[2]), b = project(q[0], q[1], q[2]); g.moveTo(a[0], a[1]); g.lineTo(b[0], b[1]); }
  function robotPoint(f, i) { var o = 3 * (f * D.points + i); return [R[o], R[o + 1], R[o + 2]]; }
  function actorPoint(j, i) { var o = 3 * (j * D.actor.count + i); return [A[o], A[o + 1] + D.actor.offset, A[o + 2]]; }
  function polygon(pts, fill, stroke) {
    g.beginPath();
    for (var i = 0; i < pts.length; ++i) { var s = project(pts[i][0], pts[i][1], pts[i][2]); if (i) g.lineTo(s[0], s[1]); else g.moveTo(s[0], s[1]); }
    g.closePath(); if (fill) { g.fillStyle = fill; g.fill(); } if (stroke) { g.strokeStyle = stroke; g.stroke(); }
  }
  function draw() {
    g.clearRect(0, 0, W, H); g.fillStyle = '#fafafa'; g.fillRect(0, 0, W, H);
    var fz = D.floor, s = 0.1, n = Math.ceil((0.5 * D.height + (A ? D.actor.offset / 2 : 0) + 0.2) / s);
    g.lineWidth = 1; g.strokeStyle = '#e0e0e0'; g.beginPath();
    for (var i = -n; i <= n; ++i) {
      line([D.centre[0] + i * s, cy - n * s, fz], [D.centre[0] + i * s, cy + n * s, fz]);
      line([D.centre[0] - n * s, cy + i * s, fz], [D.centre[0] + n * s, cy + i * s, fz]);
    }
    g.stroke();
    var si = D.support_index[k];
    if (si >= 0) {
      var sp = D.supports[si], pts = [];
      for (var i = 0; i + 1 < sp.length; i += 2) pts.push([sp[i] / 1000, sp[i + 1] / 1000, fz]);
      polygon(pts, 'rgba(46,125,50,0.22)', '#2e7d32');
    }
    var zr = project(ZR[2 * k], ZR[2 * k + 1], fz), zo = project(Z[2 * k], Z[2 * k + 1], fz);
    g.lineWidth = 2; g.strokeStyle = '#ef6c00'; g.beginPath(); g.arc(zr[0], zr[1], 6, 0, 2 * Math.PI); g.stroke();
    g.fillStyle = '#1565c0'; g.beginPath(); g.arc(zo[0], zo[1], 4.5, 0, 2 * Math.PI); g.fill();
    g.lineWidth = 3; g.strokeStyle = '#263238'; g.lineCap = 'round'; g.beginPath();
    for (var e = 0; e + 1 < D.edges.length; e += 2) line(robotPoint(k, D.edges[e]), robotPoint(k, D.edges[e + 1]));
    g.stroke();
    g.lineWidth = 1.5; g.strokeStyle = '#546e7a';
    for (var f = 0; f < D.soles.length; ++f) { var q = []; for (var i = 0; i < D.soles[f].length; ++i) q.push(robotPoint(k, D.soles[f][i])); polygon(q, null, '#546e7a'); }
    g.fillStyle = '#263238';
    for (var i = 0; i < D.points; ++i) { var p = robotPoint(k, i), s2 = project(p[0], p[1], p[2]); g.fillRect(s2[0] - 2, s2[1] - 2, 4, 4); }
    var t = D.time[k], shown = false;
    if (A) {
      var j = Math.round((t - D.actor.start) * D.actor.rate);
      if (j >= 0 && j < D.actor.frames) {
        shown = true; g.lineWidth = 2.5; g.strokeStyle = '#ef6c00'; g.beginPath();
        for (var e = 0; e + 1 < D.actor.edges.length; e += 2) line(actorPoint(j, D.actor.edges[e]), actorPoint(j, D.actor.edges[e + 1]));
        g.stroke(); g.fillStyle = '#ef6c00';
        for (var i = 0; i < D.actor.count; ++i) if (D.actor.valid[i]) { var p = actorPoint(j, i), s3 = project(p[0], p[1], p[2]); g.beginPath(); g.arc(s3[0], s3[1], 3, 0, 2 * Math.PI); g.fill(); }
      }
    }
    if (!labels) { finish(t); return; }
    g.fillStyle = '#333'; g.font = '13px system-ui, sans-serif';
    g.fillText('t = ' + t.toFixed(2) + ' s' + (t < D.clip_start ? '  (lead-in from standing)' : t > D.clip_end ? '  (back to standing)' : ''), 10, 20);
    g.fillStyle = '#263238'; g.fillText('robot', 10, H - 30); g.fillStyle = '#ef6c00';
    g.fillText(A ? (shown ? 'actor (retargeted landmarks)' : 'actor: outside the clip') : 'actor: not recorded', 10, H - 12);
    g.fillStyle = '#1565c0'; g.fillText('\u25cf ZMP', W - 170, H - 30); g.fillStyle = '#ef6c00'; g.fillText('\u25cb reference ZMP', W - 170, H - 12);
    finish(t);
  }
  function finish(t) {
    c.setAttribute('data-frame', String(k)); c.setAttribute('data-t', t.toFixed(3)); c.setAttribute('data-drawn', 'true');
    slider.value = String(k); label.textContent = t.toFixed(2) + ' s';
  }
  function show(f) { k = Math.max(0, Math.min(D.time.length - 1, f)); draw(); }
  function step(now) {
    if (!playing) return;
    acc += (now - last) / 1000 * D.fps; last = now;
    if (acc >= 1) { var adv = Math.floor(acc); acc -= adv; if (k + adv >= D.time.length) { show(D.time.length - 1); setPlaying(false); return; } show(k + adv); }
    requestAnimationFrame(step);
  }
  function setPlaying(on) {
    playing = on; play.textContent = on ? 'Pause' : 'Play';
    if (on) { if (k >= D.time.length - 1) show(0); acc = 0; last = performance.now(); requestAnimationFrame(step); }
  }
  function frameAt(t) { var best = 0; for (var i = 0; i < D.time.length; ++i) if (Math.abs(D.time[i] - t) < Math.abs(D.time[best] - t)) best = i; return best; }
  function fromHash() {
    var m = /(?:^#|[#&])t=([-+0-9.eE]+)/.exec(location.hash);
    if (!m) return false;
    labels = !/[#&]labels=0/.test(location.hash);
    var v = document.getElementById('viewer');
    document.getElementById('viewer_controls').style.visibility = labels ? 'visible' : 'hidden';
    // The figure alone: over the page at its top left (a screenshot needs no scrolling).
    v.style.cssText = labels ? '' : 'position:fixed;left:0;top:0;z-index:10;background:#fff;padding:8px';
    setPlaying(false); show(frameAt(parseFloat(m[1]))); if (labels) v.scrollIntoView(); return true;
  }
  play.addEventListener('click', function () { setPlaying(!playing); });
  slider.addEventListener('input', function () { setPlaying(false); show(parseInt(slider.value, 10)); });
  var drag = null;
  c.addEventListener('mousedown', function (e) { drag = [e.clientX, e.clientY, az, el]; });
  window.addEventListener('mouseup', function () { drag = null; });
  window.addEventListener('mousemove', function (e) {
    if (!drag) return;
    az = drag[2] - (e.clientX - drag[0]) * 0.01; el = Math.max(-0.2, Math.min(1.4, drag[3] + (e.clientY - drag[1]) * 0.01)); draw();
  });
  window.addEventListener('hashchange', fromHash);
  if (!fromHash()) show(0);
})();
)JS";

}  // namespace

std::vector<int> viewerSteps(int T, double rate, const ViewerOptions& opt, double* stride_out) {
  if (T <= 0) return {};
  const double stride =
      std::max({1.0, rate / opt.max_fps, opt.max_frames > 1 ? (T - 1) / static_cast<double>(opt.max_frames - 1) : T});
  const int n = static_cast<int>(std::floor((T - 1) / stride + 1e-9)) + 1;
  std::vector<int> steps;
  for (int k = 0; k < n; ++k) steps.push_back(std::min(T - 1, static_cast<int>(std::lround(k * stride))));
  if (stride_out) *stride_out = stride;
  return steps;
}

void writeRobotViewer(std::ostream& o, const Robot& robot, const ClipResult& r, const LandmarkTrack* actor,
                      const ViewerOptions& opt, const std::vector<int>* step_of_row, int steps) {
  const Model& m = robot.model;
  const int rows = r.steps(), T = step_of_row ? steps : rows;
  if (T == 0 || rows == 0) return;
  if (r.q.cols != m.nq)
    throw std::invalid_argument("the viewer: q has " + std::to_string(r.q.cols) + " columns, " + m.name + " " +
                                std::to_string(m.nq));
  // The frames: every `stride` steps, at most max_frames of them and max_fps a second; each the row of
  // its step.
  double stride = 1;
  const std::vector<int> frame_steps = viewerSteps(T, r.rate, opt, &stride);
  const int n = static_cast<int>(frame_steps.size());
  auto rowOf = [&](int s) {
    if (!step_of_row) return s;
    const auto it = std::lower_bound(step_of_row->begin(), step_of_row->end(), s);
    if (it == step_of_row->end() || *it != s)
      throw std::invalid_argument("the viewer: step " + std::to_string(s) + " is not among the rows given");
    return static_cast<int>(it - step_of_row->begin());
  };
  // The points: the bodies' joint origins, the task frames, the sole corners.
  std::vector<int> edges;
  for (int b = 1; b < m.nb; ++b) edges.insert(edges.end(), {m.parent[b], b});
  std::vector<int> task_frames;
  for (const auto& [landmark, frame] : robot.task_frames) {
    edges.insert(edges.end(), {m.frames[frame].body, m.nb + static_cast<int>(task_frames.size())});
    task_frames.push_back(frame);
  }
  std::vector<std::vector<int>> soles(2);
  int points = m.nb + static_cast<int>(task_frames.size());
  for (int s = 0; s < 2; ++s)
    for (size_t c = 0; c < robot.config.feet[s].sole_polygon.size(); ++c) soles[s].push_back(points++);
  std::vector<long> pos, zmp, zmp_ref;
  std::vector<int> support_index;
  std::vector<std::string> supports;
  std::map<std::string, int> support_id;
  std::vector<double> time;
  pos.reserve(static_cast<size_t>(n) * points * 3);
  Data data(m);
  double height = 0, floor = 0;
  Vec3 centre = Vec3::Zero();
  for (int k = 0; k < n; ++k) {
    const int i = rowOf(frame_steps[static_cast<size_t>(k)]);
    time.push_back(r.time(i, 0));
    forwardKinematics(m, data, r.q[i]);
    auto put = [&](const Vec3& p) {
      for (int c = 0; c < 3; ++c) pos.push_back(mm(p(c)));
    };
    for (int b = 0; b < m.nb; ++b) put(data.oMi[b].p);
    for (int f : task_frames) put(framePlacement(m, data, f).p);
    for (int s = 0; s < 2; ++s) {
      const Pose X = framePlacement(m, data, robot.feet[s].sole_frame);
      for (const auto& c : robot.config.feet[s].sole_polygon) put(X.act(Vec3(c.x(), c.y(), 0)));
      if (k == 0) centre += 0.5 * X.p, floor += 0.5 * X.p.z();
    }
    if (k == 0)
      for (size_t v = 0; v + 2 < pos.size(); v += 3) height = std::max(height, pos[v + 2] / 1000.0 - floor);
    zmp.insert(zmp.end(), {mm(r.zmp_output(i, 0)), mm(r.zmp_output(i, 1))});
    zmp_ref.insert(zmp_ref.end(), {mm(r.zmp_reference(i, 0)), mm(r.zmp_reference(i, 1))});
    const int count = r.support_count.rows() == rows ? static_cast<int>(r.support_count(i, 0)) : 0;
    if (count < 3) {
      support_index.push_back(-1);
      continue;
    }
    std::string poly = "[";
    for (int v = 0; v < count; ++v)
      poly +=
          (v ? "," : "") + std::to_string(mm(r.support(i, 2 * v))) + "," + std::to_string(mm(r.support(i, 2 * v + 1)));
    poly += "]";
    auto [it, added] = support_id.emplace(poly, static_cast<int>(supports.size()));
    if (added) supports.push_back(poly);
    support_index.push_back(it->second);
  }
  const bool with_actor = actor && !actor->empty() && actor->rate > 0;
  const double offset = 0.7 * std::max(height, 0.3);
  const double fps = r.rate / stride;

  o << "<section id=\"viewer\" data-frames=\"" << n << "\" data-fps=\"" << svg::number(fps, 3) << "\">\n"
    << "<canvas id=\"viewer_canvas\" width=\"880\" height=\"520\" style=\"border:1px solid #ddd;background:#fafafa;"
       "cursor:grab\"></canvas>\n<div id=\"viewer_controls\"><button id=\"viewer_play\" type=\"button\">Play</button> "
       "<input id=\"viewer_slider\" type=\"range\" min=\"0\" max=\""
    << n - 1 << "\" value=\"0\" step=\"1\" style=\"width:640px;vertical-align:middle\"> <span id=\"viewer_time\">"
    << svg::number(time[0], 2) << " s</span></div>\n<p class=\"cap\">The output drawn from its forward kinematics ("
    << n << " frames at " << svg::number(fps, 1) << " per second of the " << T << " steps"
    << (with_actor ? "); beside it, " + svg::number(offset, 2) +
                         " m to its left, the actor: the retargeted landmarks the IK followed"
                   : "; the actor's landmarks are not recorded in the .h5: the page of mrac run shows them")
    << ". On the floor the support polygon (green), the ZMP of the output (blue dot) and of the reference (orange "
       "ring). Drag to turn the view; #t=SECONDS in the address shows that time.</p>\n</section>\n";
  o << "<script id=\"viewer_data\" type=\"application/json\">{\"fps\":" << svg::number(fps, 6)
    << ",\"points\":" << points << ",\"height\":" << svg::number(height, 4) << ",\"floor\":" << svg::number(floor, 4)
    << ",\"centre\":[" << svg::number(centre.x(), 4) << "," << svg::number(centre.y(), 4) << ","
    << svg::number(centre.z(), 4) << "],\"clip_start\":" << svg::number(r.lead_in, 4)
    << ",\"clip_end\":" << svg::number(r.clip_end > 0 ? r.clip_end : time.back(), 4) << ",\"time\":[";
  for (int k = 0; k < n; ++k) o << (k ? "," : "") << svg::number(time[k], 4);
  o << "],\"edges\":[";
  for (size_t e = 0; e < edges.size(); ++e) o << (e ? "," : "") << edges[e];
  o << "],\"soles\":[";
  for (int s = 0; s < 2; ++s) {
    o << (s ? "," : "") << "[";
    for (size_t c = 0; c < soles[s].size(); ++c) o << (c ? "," : "") << soles[s][c];
    o << "]";
  }
  o << "],\"robot\":";
  deltas(o, pos, static_cast<size_t>(points) * 3);
  o << ",\"zmp\":";
  deltas(o, zmp, 2);
  o << ",\"zmp_reference\":";
  deltas(o, zmp_ref, 2);
  o << ",\"supports\":[";
  for (size_t s = 0; s < supports.size(); ++s) o << (s ? "," : "") << supports[s];
  o << "],\"support_index\":[";
  for (int k = 0; k < n; ++k) o << (k ? "," : "") << support_index[k];
  o << "]";
  if (with_actor) {
    // The actor's frames nearest the viewer's, at most as many: a long clip's track sampled again.
    const double astride = std::max(1.0, actor->rate / fps);
    const int an = static_cast<int>(std::floor((actor->p.size() - 1) / astride + 1e-9)) + 1;
    std::vector<long> ap;
    ap.reserve(static_cast<size_t>(an) * kLandmarkCount * 3);
    for (int j = 0; j < an; ++j) {
      const auto& f = actor->p[std::min(actor->p.size() - 1, static_cast<size_t>(std::lround(j * astride)))];
      for (int l = 0; l < kLandmarkCount; ++l)
        for (int c = 0; c < 3; ++c) ap.push_back(actor->valid[l] ? mm(f[l](c)) : 0);
    }
    static const Landmark E[][2] = {{Landmark::Pelvis, Landmark::Chest},     {Landmark::Chest, Landmark::Head},
                                    {Landmark::Chest, Landmark::RShoulder},  {Landmark::RShoulder, Landmark::RElbow},
                                    {Landmark::RElbow, Landmark::RHand},     {Landmark::Chest, Landmark::LShoulder},
                                    {Landmark::LShoulder, Landmark::LElbow}, {Landmark::LElbow, Landmark::LHand},
                                    {Landmark::Pelvis, Landmark::RHip},      {Landmark::RHip, Landmark::RKnee},
                                    {Landmark::RKnee, Landmark::RAnkle},     {Landmark::Pelvis, Landmark::LHip},
                                    {Landmark::LHip, Landmark::LKnee},       {Landmark::LKnee, Landmark::LAnkle}};
    o << ",\"actor\":{\"count\":" << kLandmarkCount << ",\"frames\":" << an
      << ",\"start\":" << svg::number(actor->start, 6) << ",\"rate\":" << svg::number(actor->rate / astride, 6)
      << ",\"offset\":" << svg::number(offset, 4) << ",\"valid\":[";
    for (int l = 0; l < kLandmarkCount; ++l) o << (l ? "," : "") << (actor->valid[l] ? 1 : 0);
    o << "],\"edges\":[";
    bool first = true;
    for (const auto& e : E) {
      const int a = static_cast<int>(e[0]), b = static_cast<int>(e[1]);
      if (!actor->valid[a] || !actor->valid[b]) continue;
      o << (first ? "" : ",") << a << "," << b;
      first = false;
    }
    o << "],\"p\":";
    deltas(o, ap, static_cast<size_t>(kLandmarkCount) * 3);
    o << "}";
  }
  o << "}</script>\n<script>" << kScript << "</script>\n";
}

}  // namespace mrac::formats
