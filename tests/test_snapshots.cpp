// The robot snapshots (formats/robot_snapshots): the SVG parses (TinyXML, a parser we did not
// write), the drawn points are the forward kinematics of the recorded q at one common scale in the
// right view axes, the reference is overlaid, the default and chosen times, the errors.
#include <tinyxml.h>

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "filter_fixture.hpp"
#include "mrac/filter/mrac_filter.hpp"
#include "mrac/formats/html_report.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/formats/robot_snapshots.hpp"
#include "mrac/formats/svg_common.hpp"
#include "mrac/kinematics.hpp"
#include "mrac/pipeline/feasibility.hpp"
#include "test_util.hpp"

using namespace mrac;

namespace {

// Coordinates are written to 0.1 px; a difference of two carries twice the rounding.
constexpr double kPixelTol = 0.15;

const Robot& asimo() {
  static const Robot r = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  return r;
}

VecX withJoint(VecX q, const Model& m, const char* joint, double angle) {
  const int j = m.jointIndex(joint);
  EXPECT_GE(j, 0) << joint;
  q[m.idx_q[m.bodyOfJoint(j)]] = angle;
  return q;
}

// A clip of `n` steps at 200 Hz holding `q` (and `q_ref` as its reference when given).
ClipResult holdClip(const Model& m, const VecX& q, int n, const VecX* q_ref = nullptr) {
  ClipResult r;
  r.rate = 200;
  r.q = Table(m.nq);
  r.reference_q = Table(m.nq);
  r.delta = Table(6);
  for (int k = 0; k < n; ++k) {
    r.time.append(k / 200.0);
    r.q.append(q);
    if (q_ref) r.reference_q.append(*q_ref);
    r.delta.append(Vec6::Zero());
    r.mode.append(0.0);
  }
  return r;
}

// Every element with its attributes and those of the snapshot group around it.
struct Element {
  std::string name;
  std::map<std::string, std::string> attr, group;
  double num(const char* k) const { return std::stod(attr.at(k)); }
};

void collect(const TiXmlElement* e, std::map<std::string, std::string> group, std::vector<Element>& out) {
  Element el;
  el.name = e->Value();
  for (const TiXmlAttribute* a = e->FirstAttribute(); a; a = a->Next()) el.attr[a->Name()] = a->Value();
  if (el.name == "g" && el.attr.count("class") && el.attr["class"] == "snapshot") group = el.attr;
  el.group = group;
  out.push_back(el);
  for (const TiXmlElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) collect(c, group, out);
}

std::vector<Element> parseSvg(const std::string& text) {
  TiXmlDocument doc;
  doc.Parse(text.c_str());
  EXPECT_FALSE(doc.Error()) << doc.ErrorDesc() << " at row " << doc.ErrorRow() << " col " << doc.ErrorCol();
  std::vector<Element> out;
  if (!doc.Error() && doc.RootElement()) collect(doc.RootElement(), {}, out);
  return out;
}

const Element* point(const std::vector<Element>& els, const std::string& view, const std::string& which,
                     const std::string& landmark, const std::string& t = "") {
  for (const auto& e : els)
    if (e.name == "circle" && e.attr.count("data-landmark") && e.attr.at("data-landmark") == landmark &&
        e.group.count("data-view") && e.group.at("data-view") == view && e.group.at("data-which") == which &&
        (t.empty() || e.group.at("data-t") == t))
      return &e;
  ADD_FAILURE() << "no " << landmark << " in the " << view << " view (" << which << ")";
  return nullptr;
}

// Pixels per metre from the scale bar.
double scaleOf(const std::vector<Element>& els) {
  for (const auto& e : els)
    if (e.name == "line" && e.attr.count("class") && e.attr.at("class") == "scalebar")
      return (e.num("x2") - e.num("x1")) / e.num("data-metres");
  ADD_FAILURE() << "no scale bar";
  return NAN;
}

struct World {
  Vec3 head, r_hand, l_hand;
  double ground = 0;
};
World fk(const Robot& rb, const VecX& q) {
  Data d(rb.model);
  forwardKinematics(rb.model, d, q);
  World w;
  w.head = framePlacement(rb.model, d, rb.taskFrame("head")).p;
  w.r_hand = framePlacement(rb.model, d, rb.taskFrame("r_hand")).p;
  w.l_hand = framePlacement(rb.model, d, rb.taskFrame("l_hand")).p;
  w.ground = 0.5 * (framePlacement(rb.model, d, rb.feet[0].sole_frame).p.z() +
                    framePlacement(rb.model, d, rb.feet[1].sole_frame).p.z());
  return w;
}

// A pose that is not symmetric in any view: right arm forward and up, left arm out sideways,
// waist turned.
VecX knownPose(const Robot& rb) {
  VecX q = rb.standing_q;
  q = withJoint(q, rb.model, "r_shoulder_pitch", -1.1);
  q = withJoint(q, rb.model, "l_shoulder_roll", 0.9);
  q = withJoint(q, rb.model, "waist_yaw", 0.25);
  return q;
}

}  // namespace

TEST(Snapshots, SvgParsesWithOneFigurePerViewTimeAndMotion) {
  const Robot& rb = asimo();
  const VecX q = knownPose(rb), q_ref = rb.standing_q;
  const ClipResult r = holdClip(rb.model, q, 400, &q_ref);
  formats::SnapshotOptions o;
  o.times = {0.25, 0.5, 1.0};
  const std::string svg = formats::robotSnapshotsSvg(rb, r, o);
  const std::vector<Element> els = parseSvg(svg);
  ASSERT_FALSE(els.empty());
  EXPECT_EQ(els[0].name, "svg");
  EXPECT_EQ(els[0].attr.at("id"), "snapshots");
  std::map<std::string, int> groups;
  for (const auto& e : els)
    if (e.name == "g" && e.attr.count("class") && e.attr.at("class") == "snapshot")
      ++groups[e.attr.at("data-view") + "/" + e.attr.at("data-which") + "/" + e.attr.at("data-t")];
  EXPECT_EQ(groups.size(), 2u * 2u * 3u);  // views x (output, reference) x times
  for (const char* k : {"side/output/0.2500", "front/output/1.0000", "side/reference/0.5000", "front/reference/0.2500"})
    EXPECT_EQ(groups[k], 1) << k;
  for (const char* text :
       {"t = 0.25 s", "t = 1.00 s", "side (x\u2013z)", "front (y\u2013z)", "reference (IK, unfiltered)"})
    EXPECT_NE(svg.find(text), std::string::npos) << text;
  // The standalone file parses too (the page's style inside).
  EXPECT_FALSE(parseSvg(formats::svg::standalone(svg)).empty());
}

TEST(Snapshots, PointsAreTheForwardKinematicsAtTheScaleBarsScale) {
  const Robot& rb = asimo();
  const VecX q = knownPose(rb);
  const ClipResult r = holdClip(rb.model, q, 100);
  const std::vector<Element> els = parseSvg(formats::robotSnapshotsSvg(rb, r, {}));
  const double s = scaleOf(els);
  ASSERT_GT(s, 50);
  const World w = fk(rb, q);
  ASSERT_GT((w.r_hand - w.l_hand).cwiseAbs().minCoeff(), 0.05) << "the pose must separate the hands on every axis";
  const std::vector<std::pair<const char*, Vec3>> pts = {{"head", w.head}, {"r_hand", w.r_hand}, {"l_hand", w.l_hand}};
  for (const char* view : {"side", "front"}) {
    const int axis = std::string(view) == "side" ? 0 : 1;  // side: x to the right; front: y to the right
    for (size_t a = 0; a < pts.size(); ++a)
      for (size_t b = a + 1; b < pts.size(); ++b) {
        const Element* pa = point(els, view, "output", pts[a].first);
        const Element* pb = point(els, view, "output", pts[b].first);
        ASSERT_TRUE(pa && pb);
        const Vec3 d = pts[a].second - pts[b].second;
        EXPECT_NEAR(pa->num("cx") - pb->num("cx"), s * d[axis], kPixelTol)
            << view << " " << pts[a].first << "-" << pts[b].first;
        EXPECT_NEAR(pa->num("cy") - pb->num("cy"), -s * d.z(), kPixelTol)
            << view << " " << pts[a].first << "-" << pts[b].first;
      }
  }
  // Heights are measured from the ground line under each figure.
  std::vector<double> ground;
  for (const auto& e : els)
    if (e.name == "line" && e.attr.count("class") && e.attr.at("class") == "ground") ground.push_back(e.num("y1"));
  ASSERT_EQ(ground.size(), 2u * formats::defaultSnapshotTimes(r).size());
  const Element* head_side = point(els, "side", "output", "head");
  const Element* head_front = point(els, "front", "output", "head");
  ASSERT_TRUE(head_side && head_front);
  EXPECT_NEAR(ground.front() - head_side->num("cy"), s * (w.head.z() - w.ground), kPixelTol);
  EXPECT_NEAR(ground.back() - head_front->num("cy"), s * (w.head.z() - w.ground), kPixelTol);
}

TEST(Snapshots, ViewsShowTheReferenceOffsetAlongTheirOwnAxis) {
  // The reference is the output with the base moved 6 cm forward and 2 cm to the left: the side view
  // shows the forward part only, the front view the lateral part only, and neither shows a height
  // change.
  const Robot& rb = asimo();
  const VecX q = knownPose(rb);
  VecX q_ref = q;
  q_ref.head<3>() += Vec3(0.06, 0.02, 0.0);
  const ClipResult r = holdClip(rb.model, q, 100, &q_ref);
  const std::vector<Element> els = parseSvg(formats::robotSnapshotsSvg(rb, r, {}));
  const double s = scaleOf(els);
  for (const char* lm : {"head", "r_hand", "l_hand"}) {
    const Element *so = point(els, "side", "output", lm), *sr = point(els, "side", "reference", lm);
    const Element *fo = point(els, "front", "output", lm), *fr = point(els, "front", "reference", lm);
    ASSERT_TRUE(so && sr && fo && fr);
    EXPECT_NEAR(sr->num("cx") - so->num("cx"), s * 0.06, kPixelTol) << lm;
    EXPECT_NEAR(fr->num("cx") - fo->num("cx"), s * 0.02, kPixelTol) << lm;
    EXPECT_NEAR(sr->num("cy"), so->num("cy"), kPixelTol) << lm;
    EXPECT_NEAR(fr->num("cy"), fo->num("cy"), kPixelTol) << lm;
  }
  // Seen from the front the robot's left hand is on the image's right.
  EXPECT_GT(point(els, "front", "output", "l_hand")->num("cx"), point(els, "front", "output", "r_hand")->num("cx"));
}

TEST(Snapshots, WithoutReferenceOrCapsulesOnlyTheOutputIsDrawn) {
  const Robot& rb = asimo();
  const ClipResult r = holdClip(rb.model, rb.standing_q, 50);  // no reference recorded
  formats::SnapshotOptions o;
  o.capsules = false;
  o.views = {formats::SnapshotView::Front};
  const std::string svg = formats::robotSnapshotsSvg(rb, r, o);
  EXPECT_EQ(svg.find("data-which=\"reference\""), std::string::npos);
  EXPECT_EQ(svg.find("class=\"capsules\""), std::string::npos);
  EXPECT_EQ(svg.find("data-view=\"side\""), std::string::npos);
  EXPECT_NE(svg.find("data-view=\"front\""), std::string::npos);
  EXPECT_NE(formats::robotSnapshotsSvg(rb, r, {}).find("class=\"capsules\""), std::string::npos);
}

TEST(Snapshots, DefaultTimesSpanTheLargestModificationEpisode) {
  const Robot& rb = asimo();
  ClipResult r = holdClip(rb.model, rb.standing_q, 800);  // 4 s
  r.lead_in = 0.5;
  // No modification: evenly from the end of the lead-in to the last step.
  std::vector<double> t = formats::defaultSnapshotTimes(r);
  ASSERT_EQ(t.size(), 8u);
  EXPECT_DOUBLE_EQ(t.front(), 0.5);
  EXPECT_DOUBLE_EQ(t.back(), 799 / 200.0);
  // A small episode at 0.6-0.8 s and the largest, modifying 2.0-2.2 s then synchronising to 2.6 s.
  auto episode = [&](int k0, int k1, int k_sync, double peak) {
    for (int k = k0; k < k1; ++k) {
      r.mode.data[k] = k < k_sync ? 1 : 2;
      r.delta.data[6 * k + 3] = peak * std::sin(M_PI * (k - k0) / (k1 - k0));
    }
  };
  episode(120, 160, 140, 0.002);
  episode(400, 520, 440, 0.01);
  t = formats::defaultSnapshotTimes(r);
  ASSERT_EQ(t.size(), 8u);
  EXPECT_NEAR(t.front(), 2.0 - 0.25, 1e-9);  // the episode widened by 0.25 s
  EXPECT_NEAR(t.back(), 519 / 200.0 + 0.25, 1e-9);
  for (size_t i = 1; i < t.size(); ++i) EXPECT_GT(t[i], t[i - 1]);
  for (double x : t) EXPECT_NEAR(std::round(x * 200) / 200, x, 1e-12) << "a step's time";
  // The labels give the torso shift.
  EXPECT_NE(formats::robotSnapshotsSvg(rb, r, {}).find("torso \u0394 "), std::string::npos);
}

TEST(Snapshots, ChosenTimesSnapToSteps) {
  const Robot& rb = asimo();
  const ClipResult r = holdClip(rb.model, rb.standing_q, 400);
  formats::SnapshotOptions o;
  o.times = {1.0021, 0.0, 1.9968};
  const std::string svg = formats::robotSnapshotsSvg(rb, r, o);
  for (const char* t : {"data-t=\"1.0000\"", "data-t=\"0.0000\"", "data-t=\"1.9950\""})
    EXPECT_NE(svg.find(t), std::string::npos) << t;
  o.times = {2.5};
  try {
    formats::robotSnapshotsSvg(rb, r, o);
    FAIL() << "no error for a time after the clip";
  } catch (const formats::SnapshotError& e) {
    EXPECT_STREQ(e.what(), "snapshot time 2.500 s is outside the clip (0.000 to 1.995 s)");
  }
  EXPECT_THROW(formats::checkSnapshotTimes(r, {-0.1}), formats::SnapshotError);
  EXPECT_NO_THROW(formats::checkSnapshotTimes(r, {0.0, 1.997}));  // within half a step of the last
  EXPECT_THROW(formats::robotSnapshotsSvg(rb, ClipResult{}, {}), formats::SnapshotError);
}

TEST(Snapshots, TimeSpecifications) {
  EXPECT_EQ(formats::parseSnapshotTimes("26,26.25,26.5", 200, ""), (std::vector<double>{26, 26.25, 26.5}));
  EXPECT_EQ(formats::parseSnapshotTimes("1", 200, ""), (std::vector<double>{1}));
  EXPECT_EQ(formats::parseSnapshotTimes("26:27:5", 200, ""), (std::vector<double>{26, 26.25, 26.5, 26.75, 27}));
  EXPECT_EQ(formats::parseSnapshotTimes("3:3:1", 200, ""), (std::vector<double>{3}));
  auto message = [](const std::string& spec) {
    try {
      formats::parseSnapshotTimes(spec, 200, "too many");
    } catch (const formats::SnapshotError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message("1,x"), "snapshot times \"1,x\": \"x\" is not a number (expected T1,T2,... or T0:T1:N)");
  EXPECT_EQ(message(""), "snapshot times \"\": \"\" is not a number (expected T1,T2,... or T0:T1:N)");
  EXPECT_EQ(message("1,,2"), "snapshot times \"1,,2\": \"\" is not a number (expected T1,T2,... or T0:T1:N)");
  EXPECT_EQ(message("nan"), "snapshot times \"nan\": \"nan\" is not a number (expected T1,T2,... or T0:T1:N)");
  EXPECT_EQ(message("1:2"), "snapshot window \"1:2\": expected T0:T1:N");
  EXPECT_EQ(message("1:2:0"), "snapshot window \"1:2:0\": N must be a whole number from 1 to 200");
  EXPECT_EQ(message("1:2:2.5"), "snapshot window \"1:2:2.5\": N must be a whole number from 1 to 200");
  EXPECT_EQ(message("2:1:3"), "snapshot window \"2:1:3\": T1 is before T0");
  EXPECT_EQ(message("1:2:201"), "snapshot window \"1:2:201\": N = 201 is above 200: too many (accepted: 1 to 200)");
  EXPECT_EQ(message("1:2:1e300"),
            "snapshot window \"1:2:1e300\": N = 1e+300 is above 200: too many (accepted: 1 to 200)");
  std::string list = "0";
  for (int k = 1; k <= 200; ++k) list += "," + std::to_string(k);  // 201 times
  EXPECT_EQ(message(list), "snapshot times \"" + list.substr(0, 40) + "...(" + std::to_string(list.size()) +
                               " characters)\": 201 times, above 200: too many (accepted: 1 to 200)");
}

TEST(Snapshots, InTheReportPageAndItsFigures) {
  // A filtered clip (the waving reach of test_outputs): the filter moves the torso, so the default
  // times are around that, the reference differs from the output there, and the page shows it.
  const Robot& rb = asimo();
  Data d(rb.model);
  const std::vector<test::Wave> waves = {{rb.model.jointIndex("r_shoulder_pitch"), 0.7, 2 * M_PI * 0.8, 0.0},
                                         {rb.model.jointIndex("l_shoulder_pitch"), 0.7, 2 * M_PI * 0.8, 0.0},
                                         {rb.model.jointIndex("waist_yaw"), 0.4, 2 * M_PI * 0.5, 0.3}};
  FilterOptions fo;
  fo.reference_torques = true;  // records the reference q, as mrac run does
  MracFilter f(rb, fo);
  const auto s0 = test::referenceAt(rb, d, waves, Vec3(0.03, 0.02, 0), 2 * M_PI * 0.7, 0.0);
  f.reset(s0.q, s0.v);
  ClipRecorder rec(rb, 1.0 / fo.dt, 601);
  for (int k = 0; k <= 600; ++k) {
    const double t = k * fo.dt;
    const auto s = test::referenceAt(rb, d, waves, Vec3(0.03, 0.02, 0), 2 * M_PI * 0.7, t);
    rec.record(t, f.step(s.q, s.v, s.a), s.q, s.v, s.a);
  }
  const ClipResult& r = rec.result();
  const FeasibilityReport rep = assessFeasibility(rb, r, fo.support_margin);
  ASSERT_EQ(rep.verdict, Verdict::FeasibleAfterFiltering);
  ASSERT_EQ(r.reference_q.rows(), r.steps());
  const std::string page = formats::htmlReport(rb, r, rep, "waving reach");
  const size_t at = page.find("<svg class=\"plot\" id=\"snapshots\"");
  ASSERT_NE(at, std::string::npos);
  const std::vector<Element> els = parseSvg(page.substr(at, page.find("</svg>", at) + 6 - at));
  // Somewhere in the default snapshots the output's head is off the reference's.
  double largest = 0;
  for (const double t : formats::defaultSnapshotTimes(r)) {
    const std::string ts = formats::svg::number(t, 4);
    const Element *o = point(els, "side", "output", "head", ts), *rf = point(els, "side", "reference", "head", ts);
    ASSERT_TRUE(o && rf);
    largest = std::max(largest, std::abs(o->num("cx") - rf->num("cx")));
  }
  EXPECT_GT(largest, 0.0);
  // Chosen times in the page and in the figures.
  EXPECT_NE(formats::htmlReport(rb, r, rep, "waving reach", nullptr, nullptr, {0.5}).find("data-t=\"0.5000\""),
            std::string::npos);
  bool found = false;
  for (const auto& [id, svg] : formats::reportFigures(rb, r, rep, nullptr, nullptr, {0.25, 0.75})) {
    if (id != "snapshots") continue;
    found = true;
    EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
    EXPECT_NE(svg.find("data-t=\"0.7500\""), std::string::npos);
    EXPECT_FALSE(parseSvg(svg).empty());
  }
  EXPECT_TRUE(found);
}

TEST(Snapshots, NonFiniteStateIsDrawnNowhereAndDoesNotBreakTheFigure) {
  // A hostile reference can leave NaN in a recorded q: that figure is left out of the sizing, the
  // others keep their scale, and the SVG still parses.
  const Robot& rb = asimo();
  ClipResult r = holdClip(rb.model, rb.standing_q, 100);
  formats::SnapshotOptions o;
  o.times = {0.1, 0.2};
  const double s_clean = scaleOf(parseSvg(formats::robotSnapshotsSvg(rb, r, o)));
  for (size_t i = 50 * static_cast<size_t>(r.q.cols); i < r.q.data.size(); ++i) r.q.data[i] = NAN;
  o.times = {0.1, 0.2, 0.4};
  EXPECT_NEAR(scaleOf(parseSvg(formats::robotSnapshotsSvg(rb, r, o))), s_clean, 1e-6 * s_clean);
  VecX bad = rb.standing_q;
  bad.setConstant(NAN);
  EXPECT_FALSE(parseSvg(formats::robotSnapshotsSvg(rb, holdClip(rb.model, bad, 100), {})).empty());
}
