// Bad URDFs and configs: a clear error naming the file, the element and what is wrong.
#include <filesystem>
#include <fstream>
#include <iterator>

#include "mrac/formats/robot_loader.hpp"
#include "mrac/formats/urdf_reader.hpp"
#include "test_util.hpp"

using namespace mrac;

namespace {

const char* kGoodLinks = R"(
  <link name="base"><inertial><mass value="2"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
)";

std::string robot(const std::string& body) { return "<robot name=\"t\">" + body + "</robot>"; }

std::string joint(const std::string& name, const std::string& type, const std::string& parent,
                  const std::string& child) {
  return "<joint name=\"" + name + "\" type=\"" + type + "\"><parent link=\"" + parent + "\"/><child link=\"" + child +
         "\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>";
}

// Expects the exception type and every fragment in its message.
template <typename E>
void expectError(const std::function<void()>& f, const std::vector<std::string>& fragments) {
  try {
    f();
    FAIL() << "no exception";
  } catch (const E& e) {
    const std::string msg = e.what();
    for (const auto& s : fragments)
      EXPECT_NE(msg.find(s), std::string::npos) << "message: " << msg << "\nmissing: " << s;
  }
}

void compileUrdf(const std::string& xml) { compileModel(formats::parseUrdf(xml, "bad.urdf")); }

}  // namespace

TEST(BadModel, GoodModelCompiles) {
  const Model m = compileModel(
      formats::parseUrdf(robot(std::string(kGoodLinks) + joint("j", "revolute", "base", "a")), "good.urdf"));
  EXPECT_EQ(m.nj, 1);
  EXPECT_DOUBLE_EQ(m.total_mass, 3.0);
}

TEST(BadModel, MalformedXml) {
  expectError<ModelError>([] { compileUrdf("<robot name=\"t\"><link name=\"base\">"); },
                          {"bad.urdf", "malformed URDF"});
}

TEST(BadModel, UnknownJointType) {
  expectError<ModelError>([] { compileUrdf(robot(std::string(kGoodLinks) + joint("j", "helical", "base", "a"))); },
                          {"bad.urdf", "malformed URDF", "j"});
}

TEST(BadModel, PlanarJointNotSupported) {
  expectError<ModelError>([] { compileUrdf(robot(std::string(kGoodLinks) + joint("jp", "planar", "base", "a"))); },
                          {"bad.urdf", "joint 'jp'", "not supported"});
}

TEST(BadModel, ZeroMass) {
  const std::string links =
      R"(<link name="base"><inertial><mass value="0"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
    <link name="a"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>)";
  expectError<ModelError>([&] { compileUrdf(robot(links + joint("j", "revolute", "base", "a"))); },
                          {"bad.urdf", "link 'base'", "line 1", "mass must be positive"});
}

TEST(BadModel, NegativeMass) {
  const std::string links = std::string(kGoodLinks) +
                            "\n<link name=\"b\"><inertial><mass value=\"-1\"/><inertia ixx=\"0.01\" ixy=\"0\" "
                            "ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial></link>";
  expectError<ModelError>(
      [&] { compileUrdf(robot(links + joint("j", "revolute", "base", "a") + joint("k", "revolute", "a", "b"))); },
      {"bad.urdf", "link 'b'", "line 5", "mass must be positive"});
}

TEST(BadModel, InertiaNotPositiveDefinite) {
  const std::string links = std::string(kGoodLinks) +
                            "<link name=\"b\"><inertial><mass value=\"1\"/><inertia ixx=\"0.01\" ixy=\"0.02\" "
                            "ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial></link>";
  expectError<ModelError>(
      [&] { compileUrdf(robot(links + joint("j", "revolute", "base", "a") + joint("k", "revolute", "a", "b"))); },
      {"bad.urdf", "link 'b'", "not positive definite"});
}

TEST(BadModel, InertiaViolatesTriangleInequality) {
  const std::string links = std::string(kGoodLinks) +
                            "<link name=\"b\"><inertial><mass value=\"1\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" "
                            "iyy=\"0.01\" iyz=\"0\" izz=\"0.05\"/></inertial></link>";
  expectError<ModelError>(
      [&] { compileUrdf(robot(links + joint("j", "revolute", "base", "a") + joint("k", "revolute", "a", "b"))); },
      {"bad.urdf", "link 'b'", "triangle inequality"});
}

TEST(BadModel, NotATreeTwoRoots) {
  const std::string links = std::string(kGoodLinks) +
                            "<link name=\"c\"><inertial><mass value=\"1\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" "
                            "iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial></link>";
  // urdfdom itself refuses a forest.
  expectError<ModelError>([&] { compileUrdf(robot(links + joint("j", "revolute", "base", "a"))); }, {"bad.urdf"});
}

TEST(BadModel, NotATreeInDescription) {
  // A description built in code (no urdfdom): a link with two parents, and a cycle.
  ModelDescription d = test::randomTree(4, 1, false);
  d.source = "code.urdf";
  JointDescription extra = d.joints.back();
  extra.name = "second_parent";
  extra.parent = "link0";
  d.joints.push_back(extra);
  expectError<ModelError>([&] { compileModel(d); }, {"code.urdf", "has two parent joints", "not a tree"});

  ModelDescription cyc = test::randomTree(3, 2, false);
  cyc.source = "cycle.urdf";
  JointDescription back = cyc.joints.front();
  back.name = "back";
  back.parent = "link2";
  back.child = "link0";
  cyc.joints.push_back(back);
  expectError<ModelError>([&] { compileModel(cyc); }, {"cycle.urdf", "cycle"});
}

TEST(BadModel, RevoluteWithoutLimits) {
  const std::string j =
      R"(<joint name="nolim" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/></joint>)";
  expectError<ModelError>([&] { compileUrdf(robot(std::string(kGoodLinks) + j)); }, {"bad.urdf", "nolim"});
}

TEST(BadModel, MissingFile) {
  expectError<ModelError>([] { formats::readUrdf("/nonexistent/robot.urdf"); },
                          {"/nonexistent/robot.urdf", "cannot open"});
}

// Config errors.
namespace {
const char* kConfig = R"({
  "name": "t", "urdf": "t.urdf", "base_link": "base",
  "feet": {
    "right": {"link": "a", "ankle_frame": "a", "sole_frame": "a", "sole_polygon": [[0.1,-0.05],[0.1,0.05],[-0.1,0.05],[-0.1,-0.05]], "leg_joints": ["j"]},
    "left":  {"link": "a", "ankle_frame": "a", "sole_frame": "%SOLE%", "sole_polygon": [[0.1,-0.05],[0.1,0.05],[-0.1,0.05],[-0.1,-0.05]], "leg_joints": ["j"]}
  }
})";
Robot buildFromText(const std::string& config_text) {
  const ModelDescription d =
      formats::parseUrdf(robot(std::string(kGoodLinks) + joint("j", "revolute", "base", "a")), "t.urdf");
  return buildRobot(d, formats::parseRobotConfig(config_text, "t.json"));
}
std::string withSole(const std::string& s) {
  std::string c = kConfig;
  c.replace(c.find("%SOLE%"), 6, s);
  return c;
}
}  // namespace

TEST(BadConfig, GoodConfigBuilds) {
  const Robot r = buildFromText(withSole("a"));
  EXPECT_EQ(r.feet[kLeft].leg_joints.size(), 1u);
}

// The support margin a robot config asks for (docs/robot-config.md support_margin_fraction): that
// fraction of its shortest sole's length (here 0.2 m), 1.5 cm without it; out of (0, 0.5) refused.
TEST(BadConfig, SupportMarginFractionOfTheSole) {
  std::string c = withSole("a");
  EXPECT_DOUBLE_EQ(robotSupportMargin(formats::parseRobotConfig(c, "t.json")), kDefaultSupportMargin);
  const std::string at = "\"base_link\": \"base\",";
  auto with = [&](const std::string& v) {
    std::string t = c;
    t.replace(t.find(at), at.size(), at + " \"support_margin_fraction\": " + v + ",");
    return t;
  };
  EXPECT_NEAR(robotSupportMargin(formats::parseRobotConfig(with("0.15"), "t.json")), 0.03, 1e-15);
  for (const char* bad : {"0", "0.5", "-0.1"})
    expectError<ConfigError>([&] { formats::parseRobotConfig(with(bad), "t.json"); },
                             {"t.json", "support_margin_fraction", "below 0.5"});
  expectError<ConfigError>([&] { formats::parseRobotConfig(with("\"x\""), "t.json"); },
                           {"t.json", "support_margin_fraction", "expected a number"});
}

TEST(BadConfig, MissingFrame) {
  expectError<ConfigError>([] { buildFromText(withSole("no_such_frame")); },
                           {"t.json", "feet.left.sole_frame", "no_such_frame"});
}

TEST(BadConfig, MalformedJsonNamesTheLine) {
  expectError<ConfigError>([] { formats::parseRobotConfig("{\n\"name\": \"x\",\n\"urdf\": ,\n}", "bad.json"); },
                           {"bad.json", "line 3", "malformed JSON"});
}

TEST(BadConfig, MissingField) {
  expectError<ConfigError>([] { formats::parseRobotConfig(R"({"urdf": "x.urdf"})", "bad.json"); },
                           {"bad.json", "base_link", "missing"});
}

TEST(BadConfig, WrongType) {
  std::string c = withSole("a");
  const std::string v0 = "[[0.1,-0.05]";
  c.replace(c.find(v0), v0.size(), "[[\"x\", -0.05]");
  expectError<ConfigError>([&] { buildFromText(c); }, {"t.json", "feet.right.sole_polygon[0]"});
}

TEST(BadConfig, ClockwiseSole) {
  std::string c = withSole("a");
  const std::string ccw = "[[0.1,-0.05],[0.1,0.05],[-0.1,0.05],[-0.1,-0.05]]";
  c.replace(c.find(ccw), ccw.size(), "[[-0.1,-0.05],[-0.1,0.05],[0.1,0.05],[0.1,-0.05]]");
  expectError<ConfigError>([&] { buildFromText(c); }, {"t.json", "feet.right.sole_polygon", "counter-clockwise"});
}

// Unknown keys are refused with the file, the line and the nearest known key, at every level the config
// defines (issue 13); the keys of free-form objects (standing_posture, task_frames, ...) are names.
TEST(BadConfig, UnknownKeysNameTheLineAndTheNearestKey) {
  const std::string c = withSole("a");
  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = c;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  const std::string close = "\n  }\n}";
  struct Row {
    std::string text, says;
  };
  const std::vector<Row> rows = {
      {with("\"base_link\": \"base\",", "\"base_link\": \"base\",\n  \"colision_capsules\": [],"),
       "t.json: line 3: colision_capsules: unknown key (did you mean 'collision_capsules'?)"},
      {with(close,
            "\n  },\n  \"collision_capsules\": [{\"link\": \"a\", \"p0\": [0,0,0], \"p1\": [0,0,0.1],\n \"raduis\": "
            "0.1}]\n}"),
       "t.json: line 8: collision_capsules[0].raduis: unknown key (did you mean 'radius'?)"},
      {with(close,
            "\n  },\n  \"gains\": {\"upper_body\": {\"kp\": 1, \"kv\": 1,\n  \"joints\": {\"j\": {\"kp\": 1, \"kv\": "
            "1, \"kd\": 2}}}}\n}"),
       "t.json: line 8: gains.upper_body.joints.j.kd: unknown key (did you mean 'kp'?)"},
      {with("\"right\": {", "\"rigth\": {"), "t.json: line 4: feet.rigth: unknown key (did you mean 'right'?)"},
      {with(close, "\n  },\n  \"robot_notes\": \"x\"\n}"),
       "t.json: line 7: robot_notes: unknown key; the keys of a robot config are name, urdf"},
  };
  for (const Row& r : rows) {
    SCOPED_TRACE(r.text);
    expectError<ConfigError>([&] { formats::parseRobotConfig(r.text, "t.json"); }, {r.says});
  }
  // Free-form objects take any name; the shipped robots' configs pass.
  EXPECT_NO_THROW(
      formats::parseRobotConfig(with(close, "\n  },\n  \"standing_posture\": {\"anything\": 0.1}\n}"), "t.json"));
  // (their config text alone: H1's and TALOS's URDFs are in the corpus, which may be absent)
  for (const char* r : {"asimo", "h1", "talos"}) {
    const std::string path = std::string(MRAC_MODELS_DIR) + "/" + r + "/" + r + ".json";
    std::ifstream in(path);
    ASSERT_TRUE(in) << path;
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NO_THROW(formats::parseRobotConfig(text, path)) << r;
  }
}

TEST(BadConfig, UnknownLegJoint) {
  std::string c = withSole("a");
  c.replace(c.find("[\"j\"]"), 5, "[\"nope\"]");
  expectError<ConfigError>([&] { buildFromText(c); }, {"t.json", "feet.right.leg_joints", "nope"});
}

TEST(BadConfig, MissingConfigFile) {
  expectError<ConfigError>([] { formats::loadRobot("/nonexistent/robot.json"); },
                           {"/nonexistent/robot.json", "cannot open"});
}
