#include "mrac/formats/bvh_reader.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <unordered_set>

#include "mrac/formats/mocap_text.hpp"

namespace mrac::formats {

using detail::iequals;
using detail::LineReader;
using detail::nextToken;
using detail::quoted;

namespace {

constexpr double kDegToRad = M_PI / 180.0;
constexpr int kMaxJoints = 100000;

/// The hierarchy section as a token stream over lines.
class HierarchyTokens {
 public:
  explicit HierarchyTokens(LineReader& r) : r_(r) {}
  /// The next token, reading lines as needed; empty at the end of the file.
  std::string_view next() {
    for (;;) {
      const std::string_view t = nextToken(rest_);
      if (!t.empty()) return t;
      if (!r_.next()) return {};
      rest_ = r_.line();
    }
  }
  /// What is left of the current line (and consumes it).
  std::string_view restOfLine() {
    const std::string_view s = rest_;
    rest_ = {};
    return s;
  }
  long line() const { return r_.number(); }

 private:
  LineReader& r_;
  std::string_view rest_;
};

struct OpenBlock {
  int joint;
  long line;
};

/// Where each joint's channels sit in a frame line.
struct JointPlan {
  int n_rot = 0, rot_axis[3] = {0, 0, 0}, rot_col[3] = {0, 0, 0};
  int n_pos = 0, pos_axis[3] = {0, 0, 0}, pos_col[3] = {0, 0, 0};
};

bool parseChannel(std::string_view tok, Channel& c) {
  static const char* names[6] = {"xposition", "yposition", "zposition", "xrotation", "yrotation", "zrotation"};
  for (int k = 0; k < 6; ++k)
    if (iequals(tok, names[k])) {
      c = static_cast<Channel>(k);
      return true;
    }
  return false;
}

std::string trim(std::string_view s) {
  size_t a = 0, b = s.size();
  while (a < b && detail::isSpace(s[a])) ++a;
  while (b > a && detail::isSpace(s[b - 1])) --b;
  return std::string(s.substr(a, b - a));
}

/// "Frames: 120" / "Frame Time: 0.0083": the text after the keyword words (any case) and a colon.
bool afterKeyword(const std::string& line, std::initializer_list<std::string_view> words, std::string_view& value) {
  std::string_view rest = line;
  for (std::string_view w : words) {
    while (!rest.empty() && detail::isSpace(rest.front())) rest.remove_prefix(1);
    if (rest.size() < w.size() || !iequals(rest.substr(0, w.size()), w)) return false;
    rest.remove_prefix(w.size());
  }
  if (rest.empty() || !(rest.front() == ':' || detail::isSpace(rest.front()))) return false;
  while (!rest.empty() && (detail::isSpace(rest.front()) || rest.front() == ':')) rest.remove_prefix(1);
  while (!rest.empty() && detail::isSpace(rest.back())) rest.remove_suffix(1);
  value = rest;
  return true;
}

bool blank(const std::string& line) {
  for (char c : line)
    if (!detail::isSpace(c)) return false;
  return true;
}

double guessMetresPerUnit(const std::vector<SkeletonJoint>& joints, std::string* name) {
  // Tree diameter (longest joint-to-joint path, summing offset lengths): two farthest-point sweeps.
  const size_t n = joints.size();
  std::vector<std::vector<std::pair<int, double>>> adj(n);
  for (size_t j = 1; j < n; ++j) {
    const double w = joints[j].offset.norm();
    adj[j].emplace_back(joints[j].parent, w);
    adj[static_cast<size_t>(joints[j].parent)].emplace_back(static_cast<int>(j), w);
  }
  auto farthest = [&](int s, double& dist) {
    std::vector<double> d(n, -1.0);
    std::vector<int> stack{s};
    d[static_cast<size_t>(s)] = 0.0;
    int best = s;
    while (!stack.empty()) {
      const int u = stack.back();
      stack.pop_back();
      if (d[static_cast<size_t>(u)] > d[static_cast<size_t>(best)]) best = u;
      for (const auto& [v, w] : adj[static_cast<size_t>(u)])
        if (d[static_cast<size_t>(v)] < 0) {
          d[static_cast<size_t>(v)] = d[static_cast<size_t>(u)] + w;
          stack.push_back(v);
        }
    }
    dist = d[static_cast<size_t>(best)];
    return best;
  };
  double diameter = 0.0;
  if (n > 1) farthest(farthest(0, diameter), diameter);
  struct Unit {
    const char* name;
    double metres;
  };
  static const Unit units[] = {{"m", 1.0}, {"cm", 0.01}, {"mm", 0.001}, {"inch", 0.0254}, {"cmu", 0.0254 / 0.45}};
  constexpr double kHumanDiameter = 2.2;  // metres: toe to fingertip or toe to toe of an adult skeleton
  const Unit* best = &units[0];
  if (diameter > 0) {
    double err = 1e300;
    for (const Unit& u : units) {
      const double e = std::abs(std::log(diameter * u.metres / kHumanDiameter));
      if (e < err) {
        err = e;
        best = &u;
      }
    }
  }
  if (name) *name = best->name;
  return best->metres;
}

// The reader's stages over one stream: the hierarchy, the units, the channel plan, the motion header
// (frame count and time, checked against the limits before anything is allocated), the frames.
class BvhParser {
 public:
  BvhParser(std::istream& in, const std::string& source, const BvhReadOptions& options, long long bytes_hint)
      : r(in, source), tok(r), opt(options), size_hint(bytes_hint) {
    m.source = source;
  }
  SkeletonMotion run() {
    hierarchy();
    units();
    channelPlan();
    motionHeader();
    readFrames();
    return std::move(m);
  }

 private:
  LineReader r;
  HierarchyTokens tok;
  const BvhReadOptions& opt;
  const long long size_hint;
  SkeletonMotion m;
  std::vector<JointPlan> plan;
  int n_channels = 0;
  long long declared = -1;
  size_t keep = 0;

  // HIERARCHY ... MOTION: the joints, their offsets and channels.
  void hierarchy() {
    std::vector<long> joint_line;  // where each joint was declared
    std::vector<bool> has_offset;
    std::unordered_set<std::string> names;

    const std::string_view first_token = tok.next();
    if (first_token.empty()) r.fail("empty file: expected HIERARCHY");
    if (!iequals(first_token, "HIERARCHY")) {
      // A binary file named .bvh: say so, and print none of its bytes (control characters on a terminal).
      const std::string& first = r.line();
      for (size_t k = 0; k < first.size(); ++k) {
        const unsigned char c = static_cast<unsigned char>(first[k]);
        if ((c < 0x20 && c != '\t' && c != '\r' && c != '\f' && c != '\v') || c == 0x7f) {
          char hex[8];
          std::snprintf(hex, sizeof hex, "0x%02x", c);
          r.fail(std::string("a binary file, not BVH text (byte ") + hex + " at column " + std::to_string(k + 1) +
                 " is a control character; a BVH file is text and starts with HIERARCHY: expected HIERARCHY)");
        }
      }
      r.fail("expected HIERARCHY, got " + quoted(first_token));
    }

    std::vector<OpenBlock> stack;
    int awaiting_brace = -1;  // joint whose header was read and whose '{' must come next
    bool brace_pending = false;  // the '{' was on the header line (already consumed)
    auto addJoint = [&](std::string name, int parent, bool end_site) {
      if (static_cast<int>(m.joints.size()) >= kMaxJoints)
        r.fail("more than " + std::to_string(kMaxJoints) + " joints");
      if (end_site) {
        const std::string base = name;
        for (int k = 2; names.count(name); ++k) name = base + std::to_string(k);
      } else if (names.count(name)) {
        r.fail("duplicate joint name " + quoted(name));
      }
      names.insert(name);
      SkeletonJoint j;
      j.name = std::move(name);
      j.parent = parent;
      j.end_site = end_site;
      m.joints.push_back(std::move(j));
      joint_line.push_back(r.number());
      has_offset.push_back(false);
      awaiting_brace = static_cast<int>(m.joints.size()) - 1;
    };
    auto headerName = [&](const char* keyword) {
      std::string name = trim(tok.restOfLine());
      if (!name.empty() && name.back() == '{') {
        name = trim(std::string_view(name).substr(0, name.size() - 1));
        brace_pending = true;
      }
      if (name.empty()) r.fail(std::string(keyword) + " without a name");
      return name;
    };

    for (;;) {
      if (awaiting_brace >= 0 && brace_pending) {
        stack.push_back({awaiting_brace, r.number()});
        awaiting_brace = -1;
        brace_pending = false;
      }
      const std::string_view t = tok.next();
      if (t.empty()) {
        if (!stack.empty())
          r.fail("the file ends inside the hierarchy: joint '" +
                 m.joints[static_cast<size_t>(stack.back().joint)].name + "' opened at line " +
                 std::to_string(stack.back().line) + " is not closed with '}'");
        r.fail("the file ends before MOTION");
      }
      if (awaiting_brace >= 0) {
        if (t != "{")
          r.fail("expected '{' after the header of '" + m.joints[static_cast<size_t>(awaiting_brace)].name + "', got " +
                 quoted(t));
        stack.push_back({awaiting_brace, r.number()});
        awaiting_brace = -1;
        continue;
      }
      if (iequals(t, "ROOT")) {
        if (!stack.empty())
          r.fail("ROOT inside joint '" + m.joints[static_cast<size_t>(stack.back().joint)].name + "'");
        if (!m.joints.empty()) r.fail("a second ROOT: only one skeleton per file is supported");
        addJoint(headerName("ROOT"), -1, false);
      } else if (iequals(t, "JOINT")) {
        if (stack.empty()) r.fail("JOINT outside a ROOT block");
        const int parent = stack.back().joint;
        if (m.joints[static_cast<size_t>(parent)].end_site) r.fail("JOINT inside an End Site");
        addJoint(headerName("JOINT"), parent, false);
      } else if (iequals(t, "End")) {
        if (stack.empty()) r.fail("End Site outside a ROOT block");
        const int parent = stack.back().joint;
        if (m.joints[static_cast<size_t>(parent)].end_site) r.fail("End Site inside an End Site");
        std::string rest = trim(tok.restOfLine());
        if (!rest.empty() && rest.back() == '{') {
          rest = trim(std::string_view(rest).substr(0, rest.size() - 1));
          brace_pending = true;
        }
        if (!rest.empty() && !iequals(rest, "Site")) r.fail("expected 'End Site', got 'End " + rest + "'");
        addJoint(m.joints[static_cast<size_t>(parent)].name + "_end", parent, true);
      } else if (t == "{") {
        r.fail("unexpected '{' (a block opens only after ROOT, JOINT or End Site)");
      } else if (t == "}") {
        if (stack.empty()) r.fail("unexpected '}': no block is open");
        const int j = stack.back().joint;
        if (!has_offset[static_cast<size_t>(j)])
          r.fail("joint '" + m.joints[static_cast<size_t>(j)].name + "' (line " +
                 std::to_string(joint_line[static_cast<size_t>(j)]) + ") has no OFFSET");
        stack.pop_back();
      } else if (iequals(t, "OFFSET")) {
        if (stack.empty()) r.fail("OFFSET outside a joint");
        offset(stack.back().joint, has_offset);
      } else if (iequals(t, "CHANNELS")) {
        if (stack.empty()) r.fail("CHANNELS outside a joint");
        channels(m.joints[static_cast<size_t>(stack.back().joint)]);
      } else if (iequals(t, "MOTION")) {
        if (!stack.empty())
          r.fail("MOTION before the hierarchy is closed: joint '" +
                 m.joints[static_cast<size_t>(stack.back().joint)].name + "' opened at line " +
                 std::to_string(stack.back().line) + " has no '}'");
        if (m.joints.empty()) r.fail("MOTION before any ROOT");
        tok.restOfLine();
        break;
      } else {
        r.fail("unexpected " + quoted(t) +
               " in the hierarchy (expected ROOT, JOINT, End Site, OFFSET, CHANNELS, '{', '}' or MOTION)");
      }
    }
  }

  // OFFSET x y z of joint j, on its line.
  void offset(int j, std::vector<bool>& has_offset) {
    if (has_offset[static_cast<size_t>(j)])
      r.fail("a second OFFSET for '" + m.joints[static_cast<size_t>(j)].name + "'");
    const long line = r.number();
    Vec3 o;
    for (int k = 0; k < 3; ++k) {
      const std::string_view v = tok.next();
      if (tok.line() != line) r.failAt(line, "OFFSET needs 3 numbers on its line, got " + std::to_string(k));
      o(k) = r.parseNumber(v, std::string("OFFSET ") + "xyz"[k]);
    }
    m.joints[static_cast<size_t>(j)].offset = o;
    has_offset[static_cast<size_t>(j)] = true;
  }

  // CHANNELS n name..., on its line: n from 0 to 6, each name once.
  void channels(SkeletonJoint& J) {
    if (J.end_site) r.fail("an End Site has no CHANNELS");
    if (!J.channels.empty()) r.fail("a second CHANNELS for '" + J.name + "'");
    const long line = r.number();
    const std::string_view cnt = tok.next();
    long long n = -1;
    if (!detail::parseLong(cnt, n) || n < 0 || n > 6) r.fail("expected a channel count 0..6, got " + quoted(cnt));
    for (long long k = 0; k < n; ++k) {
      const std::string_view c = tok.next();
      if (tok.line() != line)
        r.failAt(line, "CHANNELS " + std::to_string(n) + " lists only " + std::to_string(k) + " channel names");
      Channel ch;
      if (!parseChannel(c, ch))
        r.fail("unknown channel " + quoted(c) +
               " (expected Xposition, Yposition, Zposition, Xrotation, Yrotation or Zrotation)");
      for (Channel prev : J.channels)
        if (prev == ch) r.fail("channel " + quoted(c) + " appears twice in '" + J.name + "'");
      J.channels.push_back(ch);
    }
    const std::string extra = trim(tok.restOfLine());
    if (!extra.empty()) r.fail("CHANNELS " + std::to_string(n) + " is followed by more names: " + quoted(extra));
  }

  // Metres per length unit: the option, or guessed from the skeleton's size.
  void units() {
    std::string unit_name;
    double mpu = opt.metres_per_unit;
    if (mpu > 0) {
      m.units.length_origin = "option";
      const double cands[5] = {1.0, 0.01, 0.001, 0.0254, 0.0254 / 0.45};
      const char* names5[5] = {"m", "cm", "mm", "inch", "cmu"};
      unit_name = "x" + std::to_string(mpu);
      for (int k = 0; k < 5; ++k)
        if (std::abs(mpu - cands[k]) <= 1e-12 * cands[k]) unit_name = names5[k];
    } else {
      mpu = guessMetresPerUnit(m.joints, &unit_name);
      m.units.length_origin = "guessed";
    }
    m.units.metres_per_unit = mpu;
    m.units.length_unit = unit_name;
    m.units.up = opt.up;
  }

  // Where each joint's channels sit in a frame line, and the translation tracks.
  void channelPlan() {
    plan.assign(m.joints.size(), JointPlan());
    for (size_t j = 0; j < m.joints.size(); ++j) {
      SkeletonJoint& J = m.joints[j];
      J.offset *= m.units.metres_per_unit;
      JointPlan& P = plan[j];
      for (Channel c : J.channels) {
        if (isRotation(c)) {
          P.rot_axis[P.n_rot] = channelAxis(c);
          P.rot_col[P.n_rot++] = n_channels++;
        } else {
          P.pos_axis[P.n_pos] = channelAxis(c);
          P.pos_col[P.n_pos++] = n_channels++;
        }
      }
      if (P.n_pos > 0) J.track = m.num_tracks++;
    }
    if (n_channels == 0) r.fail("the hierarchy declares no channels: there is no motion to read");
  }

  // Frames: N and Frame Time: t, each bound checked before the frame arrays are reserved.
  void motionHeader() {
    auto headerLine = [&](const char* keyword, std::initializer_list<std::string_view> words) {
      for (;;) {
        if (!r.next()) r.fail(std::string("the file ends before '") + keyword + ":'");
        if (!blank(r.line())) break;
      }
      std::string_view value;
      if (!afterKeyword(r.line(), words, value))
        r.fail(std::string("expected '") + keyword + ": ...', got " + quoted(trim(r.line())));
      return std::string(value);
    };
    const std::string frames_text = headerLine("Frames", {"Frames"});
    if (!detail::parseLong(frames_text, declared) || declared < 0)
      r.fail("expected a frame count (an integer >= 0) after 'Frames:', got " + quoted(frames_text));
    if (size_hint >= 0) {
      // Every frame line holds n_channels numbers of at least one character and a separator each.
      const long long left = size_hint - r.bytesRead();
      const long long most = left / (2LL * n_channels) + 1;
      if (declared > most)
        r.fail("the header declares " + std::to_string(declared) + " frames of " + std::to_string(n_channels) +
               " channels, but the " + std::to_string(left) + " bytes left can hold at most " + std::to_string(most));
    }
    if (declared > opt.max_frames)
      r.fail("the header declares " + std::to_string(declared) + " frames, more than the " +
             std::to_string(opt.max_frames) + " this reader accepts (BvhReadOptions::max_frames)");
    // The frame arrays: one quaternion (32 bytes) per joint and one vector (24, counted as 32) per track.
    const long long frame_bytes = 32LL * static_cast<long long>(m.joints.size() + static_cast<size_t>(m.num_tracks));
    if (declared - opt.skip_frames > opt.max_motion_bytes / frame_bytes)
      r.fail("the header declares " + std::to_string(declared) + " frames of " + std::to_string(m.joints.size()) +
             " joints: " + std::to_string((declared * frame_bytes) >> 20) + " MiB of motion, more than the " +
             std::to_string(opt.max_motion_bytes >> 20) +
             " MiB this reader accepts (BvhReadOptions::max_motion_bytes)");
    const std::string time_text = headerLine("Frame Time", {"Frame", "Time"});
    double frame_time = 0;
    if (!detail::parseDouble(time_text, frame_time) || !std::isfinite(frame_time) || frame_time <= 0)
      r.fail("expected a positive frame time in seconds after 'Frame Time:', got " + quoted(time_text));
    double rate = 1.0 / frame_time;
    if (opt.snap_rate && std::abs(rate - std::round(rate)) <= 1e-4 * rate) rate = std::round(rate);
    m.rate = rate;
    if (opt.skip_frames < 0 || opt.skip_frames > declared)
      r.fail("cannot skip " + std::to_string(opt.skip_frames) + " of the " + std::to_string(declared) + " frames");

    keep = static_cast<size_t>(declared - opt.skip_frames);

    m.spill = opt.spill;  // a block of frames at a time there (issue 18), else every frame here
    const size_t reserve = opt.spill        ? std::min<size_t>(keep, SkeletonMotion::kMotionBlock)
                           : size_hint >= 0 ? keep
                                            : std::min<size_t>(keep, 1u << 16);
    m.rotations.reserve(reserve * m.joints.size());
    m.translations.reserve(reserve * static_cast<size_t>(m.num_tracks));
  }

  // One line per frame, n_channels finite numbers each; the first skip_frames read and dropped.
  void readFrames() {
    std::vector<double> v(static_cast<size_t>(n_channels));
    long long read = 0;
    long last_frame_line = r.number();
    while (r.next()) {
      if (blank(r.line())) continue;
      if (read == declared)
        r.fail("more frame lines than the " + std::to_string(declared) + " declared by 'Frames:' (line " +
               std::to_string(last_frame_line) + " was the last)");
      std::string_view rest = r.line();
      int k = 0;
      for (;;) {
        const std::string_view tk = nextToken(rest);
        if (tk.empty()) break;
        if (k == n_channels)
          r.fail("expected " + std::to_string(n_channels) + " values (the channels of the hierarchy) on frame " +
                 std::to_string(read) + ", got more");
        double x = 0;
        if (!detail::parseDouble(tk, x))
          r.fail("frame " + std::to_string(read) + ", value " + std::to_string(k + 1) + ": expected a number, got " +
                 quoted(tk));
        if (!std::isfinite(x))
          r.fail("frame " + std::to_string(read) + ", value " + std::to_string(k + 1) + " is " + quoted(tk) +
                 ", not a finite number");
        v[static_cast<size_t>(k++)] = x;
      }
      if (k != n_channels)
        r.fail("expected " + std::to_string(n_channels) + " values (the channels of the hierarchy) on frame " +
               std::to_string(read) + ", got " + std::to_string(k));
      last_frame_line = r.number();
      if (read++ < opt.skip_frames) continue;
      const int f = m.addFrame();
      for (size_t j = 0; j < m.joints.size(); ++j) {
        const JointPlan& P = plan[j];
        if (P.n_rot > 0) {
          Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
          for (int c = 0; c < P.n_rot; ++c) {
            const double h = 0.5 * v[static_cast<size_t>(P.rot_col[c])] * kDegToRad;
            Eigen::Quaterniond a(std::cos(h), 0, 0, 0);
            a.vec()(P.rot_axis[c]) = std::sin(h);
            q = q * a;
          }
          m.rotation(f, static_cast<int>(j)) = q.normalized();
        }
        if (P.n_pos > 0) {
          Vec3& t3 = m.translation(f, m.joints[j].track);
          for (int c = 0; c < P.n_pos; ++c)
            t3(P.pos_axis[c]) = v[static_cast<size_t>(P.pos_col[c])] * m.units.metres_per_unit;
        }
      }
    }
    if (read < declared)
      r.fail("truncated motion: 'Frames:' declares " + std::to_string(declared) + " frames, the file ends after " +
             std::to_string(read));
  }
};

}  // namespace

SkeletonMotion readBvh(std::istream& in, const std::string& source, const BvhReadOptions& opt, long long size_hint) {
  return BvhParser(in, source, opt, size_hint).run();
}

SkeletonMotion readBvhString(const std::string& text, const std::string& source, const BvhReadOptions& options) {
  std::istringstream in(text);
  return readBvh(in, source, options, static_cast<long long>(text.size()));
}

SkeletonMotion readBvhFile(const std::string& path, const BvhReadOptions& options) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw MocapError(path, 0, "cannot open the BVH file");
  const long long size = static_cast<long long>(in.tellg());
  in.seekg(0);
  return readBvh(in, path, options, size);
}

}  // namespace mrac::formats
