// The catalogue of malformed and hostile inputs (issue 7, docs/robustness.md): each is written to a
// file, read through the same entry point the CLI uses, and must fail with the exact error class and
// a message naming the file and the place (the line, or the element, field or key). Resource limits
// (10^9 frames, a 1 GB line, 200,000 nested joints, 100,001 bones) must be refused before allocating.
//
// Table-driven: the text of a case marks the line the error must name with "@@" at its end (removed
// before writing); without a marker the error names no line ("file: what"), or names the element in
// `place`. tests/test_bvh.cpp, test_asf_amc.cpp and test_bad_model.cpp hold the finer-grained cases.
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <streambuf>

#include "clip_file.hpp"
#include "fuzz/h5_mutate.hpp"
#include "mrac/formats/asf_amc_reader.hpp"
#include "mrac/formats/atomic_file.hpp"
#include "mrac/formats/bvh_reader.hpp"
#include "mrac/formats/hdf5_reader.hpp"
#include "mrac/formats/hdf5_writer.hpp"
#include "mrac/formats/regular_file.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/formats/skeleton_map.hpp"
#include "mrac/formats/urdf_reader.hpp"
#include "mujoco_log.hpp"
#include "run_settings.hpp"
#include "test_util.hpp"

#ifdef MRAC_HAVE_VERIFY
#include <mujoco/mujoco.h>
#endif

namespace mrac {
namespace {

namespace fs = std::filesystem;

enum class Kind { Bvh, Asf, Amc, Urdf, Config, Params, SkeletonMap };
enum class Err { Mocap, Model, Config, Params };
const char* errName(Err e) {
  switch (e) {
    case Err::Mocap: return "MocapError";
    case Err::Model: return "ModelError";
    case Err::Config: return "ConfigError";
    case Err::Params: return "ParamsError";
  }
  return "?";
}

struct Case {
  std::string name;
  Kind kind;
  std::string text;
  Err err;
  std::string says;  // a fragment of the message: what is wrong
  std::string place;  // for non-mocap errors without a line: the element, field or key named
};

// ---- Good inputs the cases break ----------------------------------------------------------------
const std::string kBvh =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "  OFFSET 0 0 0\n"
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "  JOINT Chest\n"
    "  {\n"
    "    OFFSET 0 10 0\n"
    "    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "    End Site\n"
    "    {\n"
    "      OFFSET 0 10 0\n"
    "    }\n"
    "  }\n"
    "}\n"
    "MOTION\n"
    "Frames: 2\n"
    "Frame Time: 0.0333333\n"
    "0 90 0 0 0 0 0 0 0\n"
    "1 90 0 5 0 0 10 0 0\n";

const std::string kAsf =
    ":version 1.10\n"
    ":name t\n"
    ":units\n"
    "  mass 1.0\n"
    "  length 1\n"
    "  angle deg\n"
    ":root\n"
    "   order TX TY TZ RX RY RZ\n"
    "   axis XYZ\n"
    "   position 0 0 0\n"
    "   orientation 0 0 0\n"
    ":bonedata\n"
    "  begin\n"
    "     id 1\n"
    "     name upper\n"
    "     direction 1 0 0\n"
    "     length 10\n"
    "     axis 0 0 90 XYZ\n"
    "     dof rx ry\n"
    "  end\n"
    "  begin\n"
    "     id 2\n"
    "     name lower\n"
    "     direction 0 -1 0\n"
    "     length 5\n"
    "     axis 0 0 0 XYZ\n"
    "     dof rx\n"
    "  end\n"
    ":hierarchy\n"
    "  begin\n"
    "    root upper\n"
    "    upper lower\n"
    "  end\n";

const std::string kAmc =
    ":FULLY-SPECIFIED\n"
    ":DEGREES\n"
    "1\n"
    "root 1 2 3 0 0 90\n"
    "upper 0 90\n"
    "lower 10\n"
    "2\n"
    "root 1 2 3 0 0 0\n"
    "upper 90 0\n"
    "lower 20\n";

const std::string kLink =
    "<inertial><mass value=\"1\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" "
    "izz=\"0.01\"/></inertial>";
const std::string kUrdf =
    "<robot name=\"t\">\n"
    "  <link name=\"base\">" +
    kLink +
    "</link>\n"
    "  <link name=\"a\">" +
    kLink +
    "</link>\n"
    "  <joint name=\"j\" type=\"revolute\">\n"
    "    <parent link=\"base\"/><child link=\"a\"/><origin xyz=\"0 0 -0.1\"/><axis xyz=\"0 1 0\"/>\n"
    "    <limit lower=\"-1\" upper=\"1\" effort=\"10\" velocity=\"1\"/>\n"
    "  </joint>\n"
    "</robot>\n";

const std::string kConfig =
    "{\n"
    "  \"name\": \"t\", \"urdf\": \"good.urdf\", \"base_link\": \"base\",\n"
    "  \"feet\": {\n"
    "    \"right\": {\"link\": \"a\", \"ankle_frame\": \"a\", \"sole_frame\": \"a\",\n"
    "              \"sole_polygon\": [[0.1,-0.05],[0.1,0.05],[-0.1,0.05],[-0.1,-0.05]], \"leg_joints\": [\"j\"]},\n"
    "    \"left\":  {\"link\": \"a\", \"ankle_frame\": \"a\", \"sole_frame\": \"a\",\n"
    "              \"sole_polygon\": [[0.1,-0.05],[0.1,0.05],[-0.1,0.05],[-0.1,-0.05]], \"leg_joints\": [\"j\"]}\n"
    "  }\n"
    "}\n";

const std::string kParams = "{\n  \"rate\": 100,\n  \"speed\": 1.5,\n  \"modification\": \"paper\"\n}\n";

// A skeleton map for the demo clip (cgspeed DAZ naming), read and applied to it (docs/mocap.md).
const std::string kMap =
    "{\n"
    "  \"pelvis\": \"hip\",\n"
    "  \"r_hand\": [\"RightHand\", \"rHand\"],\n"
    "  \"chest\": \"chest\"\n"
    "}\n";

/// `s` with the first `from` replaced by `to` (the test fails when `from` is absent).
std::string R(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  if (at == std::string::npos) {
    ADD_FAILURE() << "case text lacks " << from;
    return s;
  }
  return s.replace(at, from.size(), to);
}
/// `s` up to and including the first `upto`.
std::string cut(const std::string& s, const std::string& upto) {
  EXPECT_NE(s.find(upto), std::string::npos) << upto;
  return s.substr(0, s.find(upto) + upto.size());
}

std::vector<Case> catalogue() {
  using K = Kind;
  using E = Err;
  std::vector<Case> c = {
      // BVH
      {"bvh: empty file", K::Bvh, "", E::Mocap, "empty file", ""},
      {"bvh: binary garbage", K::Bvh,
       std::string("\x7f"
                   "ELF\x02\x01\x01\0\0\0@@\n\0\0",
                   16),
       E::Mocap, "expected HIERARCHY", ""},
      {"bvh: truncated inside the hierarchy", K::Bvh,
       cut(kBvh, "    CHANNELS 3 Zrotation Xrotation Yrotation") + "@@\n", E::Mocap,
       "the file ends inside the hierarchy", ""},
      {"bvh: truncated motion", K::Bvh, cut(kBvh, "0 90 0 0 0 0 0 0 0") + "@@\n", E::Mocap, "truncated motion", ""},
      {"bvh: too few values on a frame line", K::Bvh, R(kBvh, "1 90 0 5 0 0 10 0 0", "1 90 0 5 0 0 10 0@@"), E::Mocap,
       "got 8", ""},
      {"bvh: too many values on a frame line", K::Bvh, R(kBvh, "1 90 0 5 0 0 10 0 0", "1 90 0 5 0 0 10 0 0 4@@"),
       E::Mocap, "got more", ""},
      {"bvh: NaN value", K::Bvh, R(kBvh, "1 90 0 5 0 0 10 0 0", "1 90 nan 5 0 0 10 0 0@@"), E::Mocap,
       "not a finite number", ""},
      {"bvh: Inf value", K::Bvh, R(kBvh, "1 90 0 5 0 0 10 0 0", "1 90 0 5 0 0 -inf 0 0@@"), E::Mocap,
       "not a finite number", ""},
      {"bvh: number out of range", K::Bvh, R(kBvh, "1 90 0 5 0 0 10 0 0", "1 90 0 5 0 0 1e999 0 0@@"), E::Mocap,
       "expected a number", ""},
      {"bvh: NaN offset", K::Bvh, R(kBvh, "    OFFSET 0 10 0\n", "    OFFSET 0 NaN 0@@\n"), E::Mocap,
       "not a finite number", ""},
      {"bvh: duplicate joint names", K::Bvh, R(kBvh, "  JOINT Chest", "  JOINT Hips@@"), E::Mocap,
       "duplicate joint name 'Hips'", ""},
      {"bvh: channel count 7", K::Bvh,
       R(kBvh, "CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 7 Zrotation Xrotation Yrotation@@"), E::Mocap,
       "channel count 0..6", ""},
      {"bvh: channel count above the names listed", K::Bvh,
       R(kBvh, "CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 4 Zrotation Xrotation Yrotation@@"), E::Mocap,
       "lists only 3 channel names", ""},
      {"bvh: unknown channel", K::Bvh,
       R(kBvh, "CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 3 Zrotation Wrotation Yrotation@@"), E::Mocap,
       "unknown channel 'Wrotation'", ""},
      {"bvh: zero frame time", K::Bvh, R(kBvh, "Frame Time: 0.0333333", "Frame Time: 0@@"), E::Mocap,
       "positive frame time", ""},
      {"bvh: negative frame count", K::Bvh, R(kBvh, "Frames: 2", "Frames: -2@@"), E::Mocap, "expected a frame count",
       ""},
      {"bvh: 10^9 frames declared", K::Bvh, R(kBvh, "Frames: 2", "Frames: 1000000000@@"), E::Mocap,
       "declares 1000000000 frames", ""},
      {"bvh: 10^30 frames declared", K::Bvh, R(kBvh, "Frames: 2", "Frames: 1000000000000000000000000000000@@"),
       E::Mocap, "expected a frame count", ""},
      {"bvh: a second ROOT", K::Bvh, R(kBvh, "MOTION\n", "ROOT Other@@\n{\n  OFFSET 0 0 0\n}\nMOTION\n"), E::Mocap,
       "a second ROOT", ""},
      // ASF
      {"asf: unknown angle unit", K::Asf, R(kAsf, "angle deg", "angle grad@@"), E::Mocap,
       "expected angle 'deg' or 'rad'", ""},
      {"asf: zero length unit", K::Asf, R(kAsf, "  length 1\n", "  length 0@@\n"), E::Mocap, "must be positive", ""},
      {"asf: duplicate bone names", K::Asf, R(kAsf, "name lower", "name upper@@"), E::Mocap,
       "duplicate bone name 'upper'", ""},
      {"asf: NaN direction", K::Asf, R(kAsf, "direction 0 -1 0", "direction 0 nan 0@@"), E::Mocap,
       "not a finite number", ""},
      {"asf: zero direction", K::Asf, R(kAsf, "direction 0 -1 0", "direction 0 0 0@@"), E::Mocap, "direction is zero",
       ""},
      {"asf: truncated bone block", K::Asf, cut(kAsf, "     name lower") + "@@\n", E::Mocap,
       "ends inside the bone block", ""},
      {"asf: cycle in the hierarchy", K::Asf,
       R(R(R(kAsf, "    root upper\n", "    root\n"), "    upper lower\n", "    upper lower\n    lower upper\n"),
         "  begin\n     id 1", "  begin@@\n     id 1"),
       E::Mocap, "not connected to the root", ""},
      {"asf: a bone with two parents", K::Asf, R(kAsf, "    upper lower\n", "    upper lower\n    root lower@@\n"),
       E::Mocap, "already has a parent", ""},
      // AMC (read with kAsf)
      {"amc: wrong number of values", K::Amc, R(kAmc, "upper 90 0", "upper 90@@"), E::Mocap, "the line has 1 values",
       ""},
      {"amc: Inf value", K::Amc, R(kAmc, "lower 20", "lower inf@@"), E::Mocap, "not a finite number", ""},
      {"amc: truncated frame", K::Amc, cut(kAmc, "upper 90 0") + "@@\n", E::Mocap, "the file ends inside frame 2", ""},
      {"amc: frame number jumps to 10^9", K::Amc, R(kAmc, "\n2\n", "\n1000000000@@\n"), E::Mocap, "does not follow 1",
       ""},
      {"amc: frame number at the integer limit", K::Amc,
       R(R(kAmc, "\n1\n", "\n9223372036854775807\n"), "\n2\n", "\n-9223372036854775808@@\n"), E::Mocap,
       "does not follow", ""},
      {"amc: unknown bone", K::Amc, R(kAmc, "lower 20", "elbow 20@@"), E::Mocap, "unknown bone 'elbow'", ""},
      // URDF
      {"urdf: truncated XML", K::Urdf, kUrdf.substr(0, kUrdf.size() / 2), E::Model, "malformed URDF", ""},
      {"urdf: duplicate joint names", K::Urdf,
       R(kUrdf, "</robot>",
         "  <link name=\"b\">" + kLink +
             "</link>\n  <joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/></joint>\n</robot>"),
       E::Model, "malformed URDF", "j"},
      {"urdf: joints form a cycle", K::Urdf,
       R(kUrdf, "</robot>",
         "  <joint name=\"back\" type=\"fixed\"><parent link=\"a\"/><child link=\"base\"/></joint>\n</robot>"),
       E::Model, "not a valid tree", ""},
      {"urdf: NaN mass", K::Urdf,
       R(kUrdf, "<link name=\"a\"><inertial><mass value=\"1\"/>", "<link name=\"a\"><inertial><mass value=\"nan\"/>"),
       E::Model, "carries no mass", "link 'a'"},
      {"urdf: Inf in a joint origin", K::Urdf, R(kUrdf, "xyz=\"0 0 -0.1\"", "xyz=\"0 inf -0.1\""), E::Model, "[inf]",
       "joint [j]"},
      {"urdf: NaN joint limit", K::Urdf, R(kUrdf, "upper=\"1\"", "upper=\"nan\""), E::Model,
       "(nan) is not a valid float", "joint [j]"},
      {"urdf: zero axis", K::Urdf, R(kUrdf, "<axis xyz=\"0 1 0\"/>", "<axis xyz=\"0 0 0\"/>"), E::Model, "axis",
       "joint 'j'"},
      {"urdf: unknown joint type", K::Urdf, R(kUrdf, "type=\"revolute\"", "type=\"helical\""), E::Model,
       "malformed URDF", "j"},
      // Robot config (its URDF: kUrdf beside it)
      {"config: malformed JSON", K::Config, R(kConfig, "\"base_link\": \"base\",", "\"base_link\": ,@@"), E::Config,
       "malformed JSON", ""},
      {"config: unknown foot link", K::Config, R(kConfig, "\"link\": \"a\"", "\"link\": \"toe\""), E::Config, "toe",
       "feet.right.link"},
      {"config: number out of range", K::Config, R(kConfig, "[0.1,-0.05]", "[1e999,-0.05]@@"), E::Config,
       "number overflow", ""},
      {"config: unknown joint in the standing posture", K::Config,
       R(kConfig, "\"feet\"", "\"standing_posture\": {\"knee\": 0.3},\n  \"feet\""), E::Config, "knee",
       "standing_posture"},
      {"config: an unknown joint locked in the IK", K::Config,
       R(kConfig, "\"feet\"", "\"ik_locked_joints\": [\"knee\"],\n  \"feet\""), E::Config,
       "joint 'knee' is not a moving joint", "ik_locked_joints[0]"},
      {"config: a leg joint locked in the IK", K::Config,
       R(kConfig, "\"feet\"", "\"ik_locked_joints\": [\"j\"],\n  \"feet\""), E::Config, "is a leg joint",
       "ik_locked_joints[0]"},
      {"config: ik_locked_joints not a list", K::Config,
       R(kConfig, "\"feet\"", "\"ik_locked_joints\": \"j\",\n  \"feet\""), E::Config,
       "expected an array of joint names", "ik_locked_joints"},
      // Unknown keys (issue 13: a misspelt "colision_capsules" silently turned self-collision off) and soles.
      {"config: a misspelt top-level key", K::Config,
       R(kConfig, "\"base_link\": \"base\",\n", "\"base_link\": \"base\", \"colision_capsules\": [],@@\n"), E::Config,
       "unknown key (did you mean 'collision_capsules'?)", "colision_capsules"},
      {"config: a misspelt key of a foot", K::Config,
       R(kConfig, "\"sole_frame\": \"a\",\n", "\"sole_frame\": \"a\", \"sole_polgon\": [],@@\n"), E::Config,
       "did you mean 'sole_polygon'", "feet.right.sole_polgon"},
      {"config: a sole that is not convex", K::Config,
       R(kConfig, "[[0.1,-0.05],[0.1,0.05],[-0.1,0.05]", "[[0.1,-0.05],[0.1,0.05],[0,0],[-0.1,0.05]"), E::Config,
       "not convex", "feet.right.sole_polygon[2]"},
      {"config: soles at different heights", K::Config,
       R(R(kConfig, "\"feet\": {",
           "\"extra_frames\": {\"up\": {\"parent\": \"a\", \"xyz\": [0, 0, 0.02]}},\n  \"feet\": {"),
         "\"left\":  {\"link\": \"a\", \"ankle_frame\": \"a\", \"sole_frame\": \"a\"",
         "\"left\":  {\"link\": \"a\", \"ankle_frame\": \"a\", \"sole_frame\": \"up\""),
       E::Config, "different heights", "feet.left.sole_frame"},
      {"config: a sole frame upside down", K::Config,
       R(R(kConfig, "\"feet\": {",
           "\"extra_frames\": {\"down\": {\"parent\": \"a\", \"rpy\": [3.14159, 0, 0]}},\n  \"feet\": {"),
         "\"right\": {\"link\": \"a\", \"ankle_frame\": \"a\", \"sole_frame\": \"a\"",
         "\"right\": {\"link\": \"a\", \"ankle_frame\": \"a\", \"sole_frame\": \"down\""),
       E::Config, "upside down", "feet.right.sole_frame"},
      {"config: a foot polygon of strings", K::Config, R(kConfig, "[0.1,-0.05]", "[\"x\",-0.05]"), E::Config,
       "expected a number", "feet.right.sole_polygon[0]"},
      // --params JSON
      {"params: unknown key", K::Params, R(kParams, "\"speed\"", "\"speeed\""), E::Params, "unknown parameter",
       "speeed"},
      {"params: malformed JSON", K::Params, R(kParams, "\"speed\": 1.5,", "\"speed\": 1.5,,@@"), E::Params,
       "malformed JSON", ""},
      {"params: a number as text", K::Params, R(kParams, "100", "\"fast\""), E::Params, "", "rate"},
      {"params: negative rate", K::Params, R(kParams, "100", "-100"), E::Params, "", "rate"},
      {"params: an object as a value", K::Params, R(kParams, "1.5", "{\"x\": 1}"), E::Params,
       "expected a string, number or boolean", "speed"},
      {"params: number out of range", K::Params, R(kParams, "1.5", "1e999@@"), E::Params, "number overflow", ""},
      {"params: not an object", K::Params, "[1, 2, 3]", E::Params, "expected a JSON object", ""},
      {"params: a key that is a short flag", K::Params, "{\"-o\": \"x\"}", E::Params, "unknown parameter", "-o"},
      // Every flag's range applies to the file's values too (issue 18, docs/cli.md).
      {"params: a simulation step of 1e-9 s", K::Params, R(kParams, "\"rate\": 100", "\"sim_timestep\": 1e-9"),
       E::Params, "take days", "sim_timestep"},
      {"params: a landmark smoothing of 1e6 s", K::Params, R(kParams, "\"rate\": 100", "\"landmark_smoothing\": 1e6"),
       E::Params, "above 0.5 s", "landmark_smoothing"},
      {"params: a negative length unit", K::Params, R(kParams, "\"rate\": 100", "\"units\": -1"), E::Params,
       "must be positive", "units"},
      {"params: a 309-digit rate", K::Params, R(kParams, "100", "1" + std::string(308, '0')), E::Params,
       "above 2000 Hz", "rate"},
      {"params: a speed of 1e-6", K::Params, R(kParams, "1.5", "1e-6"), E::Params, "below 0.01", "speed"},
      // --skeleton-map JSON (read, then applied to the demo clip)
      {"skeleton map: malformed JSON", K::SkeletonMap, R(kMap, "\"chest\"\n}", "\"chest\",\n}@@"), E::Mocap,
       "malformed JSON", "column 1"},
      {"skeleton map: number out of range", K::SkeletonMap, R(kMap, "\"hip\",", "1e999,@@"), E::Mocap, "malformed JSON",
       ""},
      {"skeleton map: not an object", K::SkeletonMap, "[\"hip\", \"chest\"]", E::Mocap, "expected a JSON object", ""},
      {"skeleton map: no landmark", K::SkeletonMap, "{}", E::Mocap, "maps no landmark", "the landmarks: pelvis, chest"},
      {"skeleton map: an unknown landmark", K::SkeletonMap, R(kMap, "\"chest\": \"chest\"", "\"chst\": \"chest\"@@"),
       E::Mocap, "'chst' is not a landmark (did you mean chest?", "the landmarks: pelvis, chest, head, r_shoulder"},
      {"skeleton map: a landmark given twice", K::SkeletonMap,
       R(kMap, "\"chest\": \"chest\"", "\"chest\": \"chest\",\n  \"pelvis\": \"abdomen\"@@"), E::Mocap,
       "landmark 'pelvis' given twice", ""},
      {"skeleton map: a number as a joint name", K::SkeletonMap, R(kMap, "\"hip\",", "3,@@"), E::Mocap,
       "pelvis: expected a joint name (a string), got number", ""},
      {"skeleton map: a number in a list of names", K::SkeletonMap, R(kMap, "\"rHand\"],", "1],@@"), E::Mocap,
       "r_hand[1]: expected a joint name", ""},
      {"skeleton map: an empty list", K::SkeletonMap, R(kMap, "[\"RightHand\", \"rHand\"],", "[],@@"), E::Mocap,
       "r_hand: an empty list of joint names", ""},
      {"skeleton map: an empty name", K::SkeletonMap, R(kMap, "\"hip\",", "\"\",@@"), E::Mocap, "an empty joint name",
       ""},
      {"skeleton map: a 300-character name", K::SkeletonMap,
       R(kMap, "\"hip\",", "\"" + std::string(300, 'h') + "\",@@"), E::Mocap,
       "a joint name of 300 characters (at most 256)", ""},
      {"skeleton map: a joint the clip lacks", K::SkeletonMap, R(kMap, "\"rHand\"],", "\"rHnd\"],@@"), E::Mocap,
       "r_hand: none of 'RightHand', 'rHnd' is in the skeleton of", "its closest joints: rHand"},
      {"skeleton map: one joint the clip lacks", K::SkeletonMap, R(kMap, "\"hip\",", "\"hips_joint\",@@"), E::Mocap,
       "pelvis: joint 'hips_joint' is not in the skeleton", "its closest joints: hip"},
  };
  return c;
}

const char* ext(Kind k) {
  switch (k) {
    case Kind::Bvh: return ".bvh";
    case Kind::Asf: return ".asf";
    case Kind::Amc: return ".amc";
    case Kind::Urdf: return ".urdf";
    case Kind::Config:
    case Kind::Params:
    case Kind::SkeletonMap: return ".json";
  }
  return "";
}

/// The line ("@@" marked) and the text without the marker.
std::pair<long, std::string> unmark(const std::string& text) {
  const size_t at = text.find("@@");
  if (at == std::string::npos) return {0, text};
  const long line = 1 + static_cast<long>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
  std::string t = text;
  t.erase(at, 2);
  return {line, t};
}

struct TempDir {
  fs::path dir;
  TempDir() {
    dir = fs::temp_directory_path() / ("mrac_bad_inputs_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  ~TempDir() {
    std::error_code ec;
    fs::permissions(dir, fs::perms::owner_all, ec);
    fs::remove_all(dir, ec);
  }
  std::string write(const std::string& name, const std::string& text) const {
    const fs::path p = dir / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
};

void readInput(const Case& c, const std::string& path, const TempDir& tmp) {
  switch (c.kind) {
    case Kind::Bvh: formats::readBvhFile(path); return;
    case Kind::Asf: formats::asfSkeletonMotion(formats::readAsfFile(path)); return;
    case Kind::Amc: formats::readAsfAmcFiles(tmp.write("good.asf", kAsf), path); return;
    case Kind::Urdf: compileModel(formats::readUrdf(path)); return;
    case Kind::Config: {
      tmp.write("good.urdf", kUrdf);
      formats::RobotFiles f = formats::readRobotFiles(path);
      formats::checkSoles(buildRobot(std::move(f.urdf), f.config));  // what loadRobot does
      return;
    }
    case Kind::Params: {
      CLI::App app{"t"};
      CLI::App* sub = app.add_subcommand("run");
      tool::RunSettings s;
      tool::addRunFlags(sub, s);
      s.params_file = path;
      tool::applyParamsFile(sub, s);
      return;
    }
    case Kind::SkeletonMap: {
      static const SkeletonMotion demo = formats::readBvhFile(std::string(MRAC_DATA_DIR) + "/demo_reach_wave.bvh");
      static const Robot robot = formats::loadRobot(std::string(MRAC_MODELS_DIR) + "/asimo");
      RetargetOptions o;
      o.skeleton_map = formats::readSkeletonMapFile(path);
      makeRetargetModel(demo, robot, o);
      return;
    }
  }
}

TEST(BadInputs, CatalogueOfMalformedAndHostileFiles) {
  const TempDir tmp;
  const std::vector<Case> cases = catalogue();
  EXPECT_GE(cases.size(), 50u);
  int k = 0;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const auto [line, text] = unmark(c.text);
    const std::string path = tmp.write("case" + std::to_string(k++) + ext(c.kind), text);
    std::string msg;
    Err got{};
    bool thrown = false;
    try {
      readInput(c, path, tmp);
    } catch (const MocapError& e) {
      thrown = true;
      got = Err::Mocap;
      msg = e.what();
      EXPECT_EQ(e.file(), path);
      EXPECT_EQ(e.line(), line) << msg;
      const std::string head = line > 0 ? path + ":" + std::to_string(line) + ": " : path + ": ";
      EXPECT_EQ(msg.rfind(head, 0), 0u) << msg << "\nexpected to begin with " << head;
    } catch (const ModelError& e) {
      thrown = true, got = Err::Model, msg = e.what();
    } catch (const ConfigError& e) {
      thrown = true, got = Err::Config, msg = e.what();
    } catch (const tool::ParamsError& e) {
      thrown = true, got = Err::Params, msg = e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << "wrong exception class (" << typeid(e).name() << "): " << e.what();
      continue;
    }
    if (!thrown) {
      ADD_FAILURE() << "no error";
      continue;
    }
    EXPECT_EQ(errName(got), std::string(errName(c.err))) << msg;
    EXPECT_EQ(msg.rfind(path, 0), 0u) << "the message does not begin with the file: " << msg;
    EXPECT_NE(msg.find(c.says), std::string::npos) << msg << "\nmissing: " << c.says;
    if (got != Err::Mocap && line > 0)
      EXPECT_NE(msg.find("line " + std::to_string(line)), std::string::npos) << msg << "\nmissing: line " << line;
    if (!c.place.empty()) EXPECT_NE(msg.find(c.place), std::string::npos) << msg << "\nmissing the place: " << c.place;
  }
}

// ---- Resource limits: refused before allocating, never an out-of-memory kill ---------------------

/// An endless stream of one character (then '\n' after `length` bytes): a 1 GB line without 1 GB of memory.
class LongLine : public std::streambuf {
 public:
  LongLine(std::string prefix, long long length) : prefix_(std::move(prefix)), left_(length) {}
  long long served() const { return served_; }

 protected:
  int_type underflow() override {
    if (left_ <= 0) return traits_type::eof();
    size_t n = 0;
    for (; n < buf_.size() && pos_ < prefix_.size(); ++n) buf_[n] = prefix_[pos_++];
    for (; n < buf_.size() && left_ > 0; ++n, --left_) buf_[n] = left_ == 1 ? '\n' : '1';
    served_ += static_cast<long long>(n);
    setg(buf_.data(), buf_.data(), buf_.data() + n);
    return traits_type::to_int_type(buf_[0]);
  }

 private:
  std::string prefix_;
  size_t pos_ = 0;
  long long left_, served_ = 0;
  std::array<char, 1 << 16> buf_{};
};

TEST(BadInputs, AGigabyteLineIsRefusedAfterSixteenMebibytes) {
  const std::string header = cut(kBvh, "Frame Time: 0.0333333\n");
  LongLine sb(header, 1LL << 30);
  std::istream in(&sb);
  try {
    formats::readBvh(in, "long.bvh");
    FAIL() << "no error";
  } catch (const MocapError& e) {
    EXPECT_EQ(e.line(), 19) << e.what();
    EXPECT_NE(std::string(e.what()).find("longer than 16 MiB"), std::string::npos) << e.what();
  }
  EXPECT_LT(sb.served(), 20LL << 20);  // stopped reading at the limit
  // The same in the ASF and AMC readers (one LineReader).
  LongLine asf(":version 1.10\n", 1LL << 30);
  std::istream in2(&asf);
  EXPECT_THROW(formats::readAsf(in2, "long.asf"), MocapError);
}

TEST(BadInputs, DeclaredSizesAreRefusedBeforeAllocating) {
  const TempDir tmp;
  // 200,000 nested joints: refused at the 100,001st.
  {
    std::string t = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Zrotation\n";
    long bad_line = 0;
    for (int k = 0; k < 200000; ++k) {
      t += "JOINT j" + std::to_string(k) + "\n{\nOFFSET 0 1 0\n";
      if (k == 99999) bad_line = 5 + 3 * k + 1;
    }
    const std::string p = tmp.write("deep.bvh", t);
    try {
      formats::readBvhFile(p);
      FAIL() << "no error";
    } catch (const MocapError& e) {
      EXPECT_EQ(e.line(), bad_line) << e.what();
      EXPECT_NE(std::string(e.what()).find("more than 100000 joints"), std::string::npos) << e.what();
    }
  }
  // 50,000 joints without channels and 1,000 frames of the root's 6: 1.6 GB of motion from a 100 kB file.
  {
    std::string t =
        "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Xrotation Yrotation Zrotation\n";
    for (int k = 0; k < 50000; ++k) t += "JOINT j" + std::to_string(k) + "\n{\nOFFSET 0 1 0\n";
    t += "End Site\n{\nOFFSET 0 1 0\n}\n";
    for (int k = 0; k <= 50000; ++k) t += "}\n";
    const long frames_line = 1 + static_cast<long>(std::count(t.begin(), t.end(), '\n')) + 1;
    t += "MOTION\nFrames: 1000\nFrame Time: 0.01\n";
    for (int k = 0; k < 1000; ++k) t += "0 0 0 0 0 0\n";
    const std::string p = tmp.write("wide.bvh", t);
    try {
      formats::readBvhFile(p);
      FAIL() << "no error";
    } catch (const MocapError& e) {
      EXPECT_EQ(e.line(), frames_line) << e.what();
      EXPECT_NE(std::string(e.what()).find("max_motion_bytes"), std::string::npos) << e.what();
    }
  }
  // 100,001 ASF bones.
  {
    std::string t = ":units\n  length 1\n:root\n  order TX TY TZ RX RY RZ\n:bonedata\n";
    for (int k = 0; k <= 100000; ++k) t += "begin\nname b" + std::to_string(k) + "\ndirection 1 0 0\nlength 1\nend\n";
    const std::string p = tmp.write("wide.asf", t);
    try {
      formats::readAsfFile(p);
      FAIL() << "no error";
    } catch (const MocapError& e) {
      EXPECT_EQ(e.line(), 5 + 5 * 100000 + 1) << e.what();
      EXPECT_NE(std::string(e.what()).find("more than 100000 bones"), std::string::npos) << e.what();
    }
  }
  // An AMC whose frames would outgrow the motion budget (a small budget stands for 1 GiB).
  {
    formats::AsfAmcReadOptions o;
    o.max_motion_bytes = 10 * 32 * 5;  // 10 frames of 5 joints (root, upper, lower, lower_end + track)
    std::string amc = ":DEGREES\n";
    for (int f = 1; f <= 20; ++f) amc += std::to_string(f) + "\nroot 0 0 0 0 0 0\nupper 0 0\nlower 0\n";
    try {
      formats::readAmcString(formats::readAsfString(kAsf, "t.asf"), amc, "long.amc", o);
      FAIL() << "no error";
    } catch (const MocapError& e) {
      EXPECT_EQ(e.line(), 2 + 4 * 10) << e.what();  // the 11th frame's number
      EXPECT_NE(std::string(e.what()).find("max_motion_bytes"), std::string::npos) << e.what();
    }
  }
}

// ---- Outputs: a read-only or full folder is an OutputError naming the file -----------------------

TEST(BadInputs, ReadOnlyOrFullOutputFolder) {
  const TempDir tmp;
  // Read-only: as root, permissions do not stop writes; /proc refuses new files for everyone.
  std::string ro = (tmp.dir / "ro").string();
  if (::geteuid() == 0) {
    ro = "/proc";
  } else {
    fs::create_directories(ro);
    fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
  }
  const std::string target = ro + "/x.report.json";
  try {
    formats::writeFileAtomic(target, "{}");
    FAIL() << "no error";
  } catch (const formats::OutputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(target, 0), 0u) << e.what();
  }
  // A file where the folder should be.
  const std::string file = tmp.write("not_a_folder", "x");
  EXPECT_THROW(formats::writeFileAtomic(file + "/x.csv", "x"), formats::OutputError);
  // Full: a file size limit makes writes fail as a full disk does (SIGXFSZ ignored → EFBIG).
  const std::string big = (tmp.dir / "big.csv").string();
  struct rlimit old {};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
  auto* previous = ::signal(SIGXFSZ, SIG_IGN);
  struct rlimit small = old;
  small.rlim_cur = 4096;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string msg;
  try {
    formats::writeFileAtomic(big, std::string(1 << 20, 'x'));
  } catch (const formats::OutputError& e) {
    msg = e.what();
  }
  ::setrlimit(RLIMIT_FSIZE, &old);
  ::signal(SIGXFSZ, previous);
  EXPECT_EQ(msg.rfind(big, 0), 0u) << msg;
  EXPECT_NE(msg.find("disk full"), std::string::npos) << msg;
  // No temporary is left behind.
  for (const auto& e : fs::directory_iterator(tmp.dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
}

// ---- Special files given as inputs, temporary names ----------------------------------------------

// A device, a FIFO or a folder is refused before any read (a FIFO must not block the open); a file is
// never read past limit + 1 bytes, also when its size says less (/proc files say 0).
TEST(BadInputs, OnlyRegularFilesAndNeverPastTheLimit) {
  const TempDir tmp;
  std::string text, error;
  EXPECT_FALSE(formats::readRegularFile("/dev/zero", 1 << 20, text, error));
  EXPECT_EQ(error, "a device, not a regular file");
  const std::string fifo = (tmp.dir / "pipe").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_FALSE(formats::readRegularFile(fifo, 1 << 20, text, error));  // returns at once: no writer needed
  EXPECT_NE(error.find("FIFO"), std::string::npos) << error;
  EXPECT_NE(formats::notRegularFileReason(fifo).find("FIFO"), std::string::npos);
  EXPECT_FALSE(formats::readRegularFile(tmp.dir.string(), 1 << 20, text, error));
  EXPECT_EQ(error, "a folder, not a file");
  EXPECT_FALSE(formats::readRegularFile((tmp.dir / "missing").string(), 1 << 20, text, error));
  EXPECT_NE(error.find("no such file"), std::string::npos) << error;
  fs::create_symlink("loop", tmp.dir / "loop");
  EXPECT_EQ(formats::notRegularFileReason((tmp.dir / "loop").string()), "a symbolic link loop");
  // Size: the limit itself is fine, one byte more is not.
  const std::string f = tmp.write("ten", "0123456789");
  EXPECT_TRUE(formats::readRegularFile(f, 10, text, error)) << error;
  EXPECT_EQ(text, "0123456789");
  EXPECT_FALSE(formats::readRegularFile(f, 9, text, error));
  // A file whose stat size is 0 but which holds more: read to limit + 1 bytes, then refused.
  ASSERT_EQ(fs::file_size("/proc/self/status"), 0u);
  EXPECT_FALSE(formats::readRegularFile("/proc/self/status", 16, text, error));
  EXPECT_NE(error.find("more than the 16 bytes"), std::string::npos) << error;
  EXPECT_TRUE(formats::readRegularFile("/proc/self/status", 1 << 20, text, error)) << error;
  EXPECT_NE(text.find("Name:"), std::string::npos);
  // The file-level readers say which file and why.
  try {
    formats::readUrdf("/dev/zero");
    FAIL() << "no error";
  } catch (const ModelError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("/dev/zero: cannot read the URDF file: a device", 0), 0u) << e.what();
  }
  EXPECT_THROW(formats::loadRobot(fifo), ConfigError);
}

// Only NAME.EXT.tmp-PID (and NAME.EXT.tmp-PID.N) of an output is a temporary: a clip named like one keeps its outputs.
TEST(BadInputs, TemporaryNamesAreMatchedExactly) {
  EXPECT_EQ(formats::temporaryOwner("a.h5.tmp-123"), 123);
  EXPECT_EQ(formats::temporaryOwner("summary.csv.tmp-9"), 9);
  EXPECT_EQ(formats::temporaryOwner("x.report.json.tmp-77"), 77);
  EXPECT_EQ(formats::temporaryOwner("take.tmp-1.bvh"), -1);
  EXPECT_EQ(formats::temporaryOwner("take.tmp-1.h5"), -1);
  EXPECT_EQ(formats::temporaryOwner("take.tmp-1.report.json"), -1);
  EXPECT_EQ(formats::temporaryOwner("notes.tmp-1"), -1);
  EXPECT_EQ(formats::temporaryOwner(".h5.tmp-1"), -1);
  EXPECT_EQ(formats::temporaryOwner("a.h5.tmp-"), -1);
  EXPECT_EQ(formats::temporaryOwner("a.h5.tmp-12x"), -1);
  EXPECT_EQ(formats::temporaryOwner("a.h5.tmp-123.2"), 123);  // TempFile(path, 2): a streamed record's rerun
  EXPECT_EQ(formats::temporaryOwner("a.h5.tmp-123."), -1);
  EXPECT_EQ(formats::temporaryOwner("a.h5.tmp-123.2x"), -1);
  EXPECT_EQ(formats::temporaryOwner("a.h5.tmp-.2"), -1);
  EXPECT_EQ(formats::temporaryOwner("take.h5.tmp-1.h5"), -1);
  EXPECT_EQ(formats::tempName("d/a.h5"), "d/a.h5.tmp-" + std::to_string(::getpid()));
  EXPECT_EQ(formats::TempFile("d/a.h5", 2).path(), "d/a.h5.tmp-" + std::to_string(::getpid()) + ".2");
  EXPECT_EQ(formats::TempFile("d/a.h5", 0).path(), formats::tempName("d/a.h5"));
  EXPECT_FALSE(formats::processIsDead(::getpid()));
}

#ifdef MRAC_HAVE_VERIFY
// MuJoCo's warnings land in the output folder's MUJOCO_LOG.TXT, not in the current folder's.
TEST(BadInputs, MujocoLogIsKeptInTheOutputFolder) {
  const TempDir tmp;
  const fs::path cwd = fs::current_path(), out = tmp.dir / "out", elsewhere = tmp.dir / "cwd";
  fs::create_directories(elsewhere);
  fs::current_path(elsewhere);
  tool::keepMujocoLogIn(out.string());
  mju_warning_i("mrac test warning %d", 42);
  fs::current_path(cwd);
  EXPECT_EQ(tool::mujocoLogPath(), (out / "MUJOCO_LOG.TXT").string());
  std::ifstream in(out / "MUJOCO_LOG.TXT");
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_NE(ss.str().find("WARNING: mrac test warning 42"), std::string::npos) << ss.str();
  EXPECT_FALSE(fs::exists(elsewhere / "MUJOCO_LOG.TXT"));
}
#endif

// ---- Our own output files, passed around (issue 18): every per-step table checked against the time
// length and its columns before anything is allocated or indexed; counts and codes checked before
// they index or are cast; nonsense rates and times refused; recorded JSON checked field by field.
// Each case mutates a valid output (h5test::writeSeed) with the HDF5 library.

struct H5Case {
  std::string name;
  std::function<bool(hid_t)> mutate;  // false: the mutation itself failed (a broken test)
  std::string says;  // fragments the message must hold
  std::string place;
};

const Robot& asimo() {
  static const Robot r = formats::loadRobot(MRAC_MODELS_DIR "/asimo");
  return r;
}

std::string hostileCopy(const TempDir& tmp, const std::string& seed, int k, const std::function<bool(hid_t)>& mutate) {
  const std::string path = (tmp.dir / ("hostile" + std::to_string(k) + ".h5")).string();
  fs::copy_file(seed, path, fs::copy_options::overwrite_existing);
  const hid_t f = h5test::openForWriting(path);
  EXPECT_GE(f, 0);
  const bool ok = mutate(f);
  H5Fclose(f);
  EXPECT_TRUE(ok) << "the mutation failed";
  return path;
}

TEST(BadInputs, HostileOutputFilesAreRefusedNamingTheDataset) {
  const TempDir tmp;
  const std::string seed = (tmp.dir / "seed.h5").string();
  h5test::writeSeed(seed, asimo(), MRAC_MODELS_DIR "/asimo");
  ASSERT_NO_THROW(formats::readClipOutput(seed));
  const int nq = asimo().model.nq, nv = asimo().model.nv;
  using h5test::replaceDataset;
  using h5test::setNumberAttr;
  using h5test::setStringAttr;
  using h5test::setValue;
  const hsize_t big = (hsize_t(1) << 32) + 1;
  std::vector<H5Case> cases = {
      {"polygon_count 17 (v[16] overflow)", [&](hid_t f) { return setValue(f, "support/polygon_count", 2, 0, 17); },
       "row 2: 17 is not an integer in [0, 16]", "support/polygon_count"},
      {"polygon_count 1000", [&](hid_t f) { return setValue(f, "support/polygon_count", 0, 0, 1000); },
       "not an integer in [0, 16]", "support/polygon_count"},
      {"polygon_count NaN", [&](hid_t f) { return setValue(f, "support/polygon_count", 0, 0, NAN); },
       "nan is not an integer", "support/polygon_count"},
      {"polygon_count -5", [&](hid_t f) { return setValue(f, "support/polygon_count", 7, 0, -5); },
       "row 7: -5 is not an integer", "support/polygon_count"},
      {"polygon_count 2.5", [&](hid_t f) { return setValue(f, "support/polygon_count", 0, 0, 2.5); },
       "2.5 is not an integer", "support/polygon_count"},
      {"shrunk_count 17", [&](hid_t f) { return setValue(f, "support/shrunk_count", 0, 0, 17); },
       "not an integer in [0, 16]", "support/shrunk_count"},
      {"a NaN vertex within the count", [&](hid_t f) { return setValue(f, "support/polygon", 1, 3, NAN); },
       "row 1: vertex 1 of 4 is not finite", "support/polygon"},
      {"time declared (1, 2^32 + 1)",
       [&](hid_t f) {
         return replaceDataset(f, "time", {1, big}, {});
       },
       "4294967297 columns, expected 1", "'time'"},
      {"q declared (8, 2^32 + 8)",
       [&](hid_t f) {
         return replaceDataset(f, "q", {8, big + 7}, {});
       },
       "4294967304 columns", "'q'"},
      {"q of 3 columns",
       [&](hid_t f) {
         return replaceDataset(f, "q", {8, 3}, {0.0});
       },
       "3 columns, expected 7", "'q'"},
      {"v of nv - 1 columns",
       [&](hid_t f) {
         return replaceDataset(f, "v", {8, hsize_t(nv - 1)}, {0.0});
       },
       std::to_string(nv - 1) + " columns, expected " + std::to_string(nv), "'v'"},
      {"a row short",
       [&](hid_t f) {
         return replaceDataset(f, "a", {7, hsize_t(nv)}, {0.0});
       },
       "7 rows, expected 8", "'a'"},
      {"tau a row short",
       [&](hid_t f) {
         return replaceDataset(f, "tau", {7, hsize_t(nv)}, {0.0});
       },
       "7 rows, expected 8", "'tau'"},
      {"torso/delta a row short",
       [&](hid_t f) {
         return replaceDataset(f, "torso/delta", {7, 6}, {0.0});
       },
       "7 rows, expected 8 (the length of 'time'", "'torso/delta'"},
      {"feet/left/force 2 rows",
       [&](hid_t f) {
         return replaceDataset(f, "feet/left/force", {2, 3}, {0.0});
       },
       "2 rows, expected 8", "'feet/left/force'"},
      {"reference/tau a row short",
       [&](hid_t f) {
         return replaceDataset(f, "reference/tau", {7, hsize_t(nv)}, {0.0});
       },
       "7 rows, expected 8", "'reference/tau'"},
      {"status/residual_exact empty", [&](hid_t f) { return replaceDataset(f, "status/residual_exact", {0}, {}); },
       "0 rows, expected 8", "'status/residual_exact'"},
      {"verify/filtered/cop a row short",
       [&](hid_t f) {
         return replaceDataset(f, "verify/filtered/cop", {7, 3}, {0.0});
       },
       "7 rows, expected 8 (the length of 'verify/filtered/time'", "'verify/filtered/cop'"},
      {"verify/closed_loop/tau of nj - 1 columns",
       [&](hid_t f) {
         return replaceDataset(f, "verify/closed_loop/tau", {8, hsize_t(nq - 8)}, {0.0});
       },
       "columns, expected " + std::to_string(nq - 7), "'verify/closed_loop/tau'"},
      {"verify/closed_loop/delta a row short",
       [&](hid_t f) {
         return replaceDataset(f, "verify/closed_loop/delta", {7, 6}, {0.0});
       },
       "7 rows, expected 8", "'verify/closed_loop/delta'"},
      {"time of 2e8 rows without data (1.6 GB)", [&](hid_t f) { return replaceDataset(f, "time", {200000000}, {}); },
       "declares 200000000 x 1 values but the file holds only 0 bytes", "'time'"},
      {"q of 2e8 rows without data",
       [&](hid_t f) {
         return replaceDataset(f, "q", {200000000, hsize_t(nq)}, {});
       },
       "200000000 rows, expected 8", "'q'"},
      {"time of 2e8 constant rows, deflated (1.5 MB)",
       [&](hid_t f) { return h5test::replaceDatasetDeflated(f, "time", {200000000}, 1.0); },
       "dataset 'q' has 8 rows, expected 200000000 (the length of 'time'", "'q'"},
      {"verify/filtered/time of 2e8 constant rows, deflated",
       [&](hid_t f) { return h5test::replaceDatasetDeflated(f, "verify/filtered/time", {200000000}, 1.0); },
       "dataset 'verify/filtered/cop' has 8 rows, expected 200000000 (the length of 'verify/filtered/time'",
       "'verify/filtered/cop'"},
      {"time NaN", [&](hid_t f) { return setValue(f, "time", 3, 0, NAN); }, "row 3: nan is not a finite time",
       "'time'"},
      {"time constant", [&](hid_t f) { return replaceDataset(f, "time", {8}, {0.5}); },
       "row 1: 0.5 does not follow 0.5", "'time'"},
      {"time decreasing", [&](hid_t f) { return setValue(f, "time", 5, 0, 0.01); }, "row 5: 0.01 does not follow 0.04",
       "'time'"},
      {"rate 0", [&](hid_t f) { return setNumberAttr(f, "/", "rate", 0); }, "is 0, expected a control rate",
       "attribute 'rate'"},
      {"rate -200", [&](hid_t f) { return setNumberAttr(f, "/", "rate", -200); }, "is -200, expected a control rate",
       "attribute 'rate'"},
      {"rate NaN", [&](hid_t f) { return setNumberAttr(f, "/", "rate", NAN); }, "expected a control rate",
       "attribute 'rate'"},
      {"rate 1e300", [&](hid_t f) { return setNumberAttr(f, "/", "rate", 1e300); },
       "is 1.0000000000000001e+300, expected", "attribute 'rate'"},
      {"rate as text", [&](hid_t f) { return setStringAttr(f, "/", "rate", "fast\xff"); }, "is not a number",
       "attribute 'rate'"},
      {"rate missing", [&](hid_t f) { return h5test::deleteAttr(f, "/", "rate"); }, "is missing", "attribute 'rate'"},
      {"rate of 4 values (read into one double)",
       [&](hid_t f) { return setNumberAttr(f, "/", "rate", 100, H5T_IEEE_F64LE, 4); }, "holds 4 values, expected one",
       "attribute 'rate'"},
      {"lead_in NaN", [&](hid_t f) { return setNumberAttr(f, "/", "lead_in", NAN); }, "expected a duration",
       "attribute 'lead_in'"},
      {"status/mode 7", [&](hid_t f) { return setValue(f, "status/mode", 4, 0, 7); },
       "row 4: 7 is not an integer in [0, 2]", "status/mode"},
      {"status/distribution NaN (cast to int)", [&](hid_t f) { return setValue(f, "status/distribution", 0, 0, NAN); },
       "not an integer in [0, 5]", "status/distribution"},
      {"unknown verify verdict", [&](hid_t f) { return setStringAttr(f, "verify/filtered", "verdict", "wobbles"); },
       "verify/filtered: attribute 'verdict' is not a replay verdict", "verdict"},
      {"verify verdict missing", [&](hid_t f) { return h5test::deleteAttr(f, "verify/reference", "verdict"); },
       "verify/reference: attribute 'verdict' is missing", "verdict"},
      {"closed-loop substeps 1e300 (cast to int)",
       [&](hid_t f) { return setNumberAttr(f, "verify/closed_loop", "substeps", 1e300); }, "attribute 'substeps'",
       "verify/closed_loop"},
      {"closed-loop distribution unknown",
       [&](hid_t f) { return setStringAttr(f, "verify/closed_loop", "distribution", "random"); },
       "attribute 'distribution' is not a distribution mode", "verify/closed_loop"},
      {"closed-loop median as text",
       [&](hid_t f) { return setStringAttr(f, "verify/closed_loop", "cop_agreement_median", "1 cm"); },
       "attribute 'cop_agreement_median' is not a number", "verify/closed_loop"},
      {"closed-loop mode 3", [&](hid_t f) { return setValue(f, "verify/closed_loop/mode", 0, 0, 3); },
       "not an integer in [0, 2]", "verify/closed_loop/mode"},
      {"joint_names one short",
       [&](hid_t f) {
         return h5test::deleteLink(f, "joint_names") && replaceDataset(f, "joint_names", {hsize_t(nq - 8)}, {0.0});
       },
       "is not a list of strings", "'joint_names'"},
      {"time of strings",
       [&](hid_t f) {
         const hid_t t = H5Tcopy(H5T_C_S1);
         H5Tset_size(t, 8);
         const bool ok = replaceDataset(f, "time", {8}, {}, t);
         H5Tclose(t);
         return ok;
       },
       "is not numeric", "'time'"},
      {"a table of rank 3",
       [&](hid_t f) {
         return replaceDataset(f, "com", {8, 3, 1}, {0.0});
       },
       "rank 3, expected 1 or 2", "'com'"},
  };
  int k = 0;
  for (const H5Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = hostileCopy(tmp, seed, k++, c.mutate);
    try {
      formats::readClipOutput(path);
      ADD_FAILURE() << "no error";
    } catch (const std::runtime_error& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind(path + ": ", 0), 0u) << msg;
      EXPECT_NE(msg.find(c.says), std::string::npos) << msg << "\nmissing: " << c.says;
      EXPECT_NE(msg.find(c.place), std::string::npos) << msg << "\nmissing the place: " << c.place;
      EXPECT_EQ(msg.find('\xff'), std::string::npos) << msg;
    }
  }
}

// A declared length of compressible values (issue 18, the path left open): a constant `time` of 2·10⁸
// rows deflates to ~1.5 MB, within the compression bound, and was read whole (1.6 GB) before its
// increasing-time check. Now `q`'s declared rows are compared first, and a time as long as `q` is read
// in blocks, each checked before the next is allocated. Each file is read in a child process, whose
// peak RSS growth is measured.
TEST(BadInputs, CompressedTimeIsRefusedBeforeItIsAllocated) {
  const TempDir tmp;
  const std::string seed = (tmp.dir / "seed.h5").string();
  h5test::writeSeed(seed, asimo(), MRAC_MODELS_DIR "/asimo");
  const hsize_t nq = static_cast<hsize_t>(asimo().model.nq), rows = hsize_t(1) << 23;  // 64 MB of time, 2.7 GB of q
  struct Case {
    const char* name;
    std::function<bool(hid_t)> mutate;
    std::string says;
  };
  const std::vector<Case> cases = {
      {"time of 2e8 constant rows, q of 8",
       [](hid_t f) { return h5test::replaceDatasetDeflated(f, "time", {200000000}, 1.0); },
       "dataset 'q' has 8 rows, expected 200000000 (the length of 'time'; truncated file?)"},
      {"time and q of 2^23 constant rows",
       [&](hid_t f) {
         return h5test::replaceDatasetDeflated(f, "time", {rows}, 1.0) &&
                h5test::replaceDatasetDeflated(f, "q", {rows, nq}, 0.0);
       },
       "dataset 'time' row 1: 1 does not follow 1 (time must increase)"},
  };
  int k = 0;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = hostileCopy(tmp, seed, k++, c.mutate);
    EXPECT_LT(fs::file_size(path), 8u << 20) << "a small file";
    const std::string result = (tmp.dir / "result.txt").string();
    const pid_t child = fork();
    if (child == 0) {
      rusage before{}, after{};
      getrusage(RUSAGE_SELF, &before);
      std::string msg = "no error";
      try {
        formats::readClipOutput(path);
      } catch (const std::exception& e) {
        msg = e.what();
      }
      getrusage(RUSAGE_SELF, &after);
      std::ofstream(result) << (after.ru_maxrss - before.ru_maxrss) << "\n" << msg;
      _exit(0);
    }
    int status = 0;
    ASSERT_EQ(waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
    std::ifstream in(result);
    long growth_kb = -1;
    std::string msg;
    in >> growth_kb;
    in.get();
    std::getline(in, msg);
    EXPECT_EQ(msg, path + ": " + c.says);
    EXPECT_LT(growth_kb, 32 * 1024) << "peak RSS grew by " << growth_kb << " kB";
    std::printf("%s: peak RSS grew by %ld kB\n", c.name, growth_kb);
  }
}

// Valid HDF5 another tool may write: an integer-typed rate, fixed-length string attributes.
TEST(BadInputs, OutputFilesWithIntegerOrFixedLengthAttributesAreRead) {
  const TempDir tmp;
  const std::string seed = (tmp.dir / "seed.h5").string();
  h5test::writeSeed(seed, asimo(), MRAC_MODELS_DIR "/asimo");
  const std::string path = hostileCopy(tmp, seed, 0, [](hid_t f) {
    return h5test::setNumberAttr(f, "/", "rate", 100, H5T_STD_I32LE) &&
           h5test::setNumberAttr(f, "/", "lead_in", 0, H5T_STD_U8LE) &&
           h5test::setStringAttr(f, "/", "format", "mrac clip output", true) &&
           h5test::setStringAttr(f, "verify/filtered", "verdict", "tips", true);
  });
  const formats::ClipFile c = formats::readClipOutput(path);
  EXPECT_EQ(c.result.rate, 100);
  EXPECT_EQ(c.result.steps(), 8);
  ASSERT_TRUE(c.verification.has_value());
  EXPECT_EQ(c.verification->filtered.verdict, verify::ReplayVerdict::Tips);
  EXPECT_EQ(c.result.joint_names.size(), static_cast<size_t>(asimo().model.nj));
}

// The recorded report and parameters (JSON attributes) carried over by `mrac report` / `verify`
// (tool/clip_file reopenClip): malformed JSON, wrong types and out-of-range counts refused naming the
// file, the attribute and the field, with no raw bytes; absent fields tolerated.
TEST(BadInputs, HostileRecordedReportJsonIsRefusedOrTolerated) {
  const TempDir tmp;
  const std::string seed = (tmp.dir / "seed.h5").string();
  h5test::writeSeed(seed, asimo(), MRAC_MODELS_DIR "/asimo");
  struct JsonCase {
    const char* attr;
    std::string text;
    std::string says;  // empty: accepted
  };
  const std::vector<JsonCase> cases = {
      {"report", R"({"ik": {"hand_error_median_m": []}})", "attribute 'report': ik.hand_error_median_m is not a pair"},
      {"report", R"({"ik": {}})", ""},
      {"report", R"({"ik": {"min_self_collision_distance_m": null, "hand_error_p95_m": [null, 0.1]}})", ""},
      {"report", R"({"ik": 5})", "attribute 'report': ik is not an object"},
      {"report", R"({"ik": [1, 2]})", "attribute 'report': ik is not an object"},
      {"report", R"({"ik": {"hand_error_p95_m": ["a", 1]}})", "ik.hand_error_p95_m[0] is not a number"},
      {"report", R"({"ik": {"not_converged_steps": 1e300}})", "ik.not_converged_steps is not a step count"},
      {"report", R"({"ik": {"torso_limited_steps": -3}})", "ik.torso_limited_steps is not a step count"},
      {"report", R"({"ik": {"collision_margin_m": "1 cm"}})", "ik.collision_margin_m is not a number"},
      {"report",
       R"({"ik": {"min_self_collision_pair": {"links": ["a", "b"], "collision_capsules": [0, 1], "at_s": 1}}})", ""},
      {"report", R"({"ik": {"min_self_collision_pair": 3}})", "ik.min_self_collision_pair is not an object"},
      {"report", R"({"ik": {"min_self_collision_pair": {"links": ["a"], "collision_capsules": [0, 1]}}})",
       "ik.min_self_collision_pair.links is not a pair of link names"},
      {"report", R"({"ik": {"min_self_collision_pair": {"links": ["a", "b"], "collision_capsules": [0, 1e300]}}})",
       "ik.min_self_collision_pair.collision_capsules[1] is not an index"},
      {"report", R"({"lost": {"lost": 1}})", "lost.lost is not true or false"},
      {"report", R"({"lost": {"lost": true, "at_s": "soon"}})", "lost.at_s is not a number"},
      {"report", R"({"lost": []})", "lost is not an object"},
      {"report", R"({"tasks": {"mode": 3}})", "tasks.mode is not a string"},
      {"report", R"({"tasks": {"actor_contacts": 1}})", "tasks.actor_contacts is not an object"},
      {"report", R"({"tasks": {"actor_contacts": {"steps": [1]}}})", "tasks.actor_contacts.steps is not a pair"},
      {"report", R"({"tasks": {"actor_contacts": {"steps": [1, -2]}}})",
       "tasks.actor_contacts.steps[1] is not a step count"},
      {"report", R"({"tasks": {"actor_contacts": {"stance_s": {"left": [[0, "1"]]}}}})",
       "tasks.actor_contacts.stance_s.left[0] is not a [begin, end] pair"},
      {"report", R"({"ik": {}, "tasks": {"actor_contacts": {"summary": "", "stance_s": {"right": []}}}})", ""},
      {"report", R"({"limit_use": {"joints": [{"name": "x", "reference_torque": -1}]}, "lost": {"lost": true}})",
       "limit_use.joints[0].reference_torque is not a non-negative number"},
      {"report", R"({"input": 3})", "attribute 'report': input is not an object"},
      {"report", R"({"input": {"clip": 3}})", "attribute 'report': input.clip is not a string"},
      {"report", R"({"input": {"parameters": [1]}})", "attribute 'report': input.parameters is not an object"},
      {"report", R"({"timing_s": []})", "attribute 'report': timing_s is not an object"},
      {"report", R"({"timing_s": {"ik": "slow"}})", "attribute 'report': timing_s.ik is not a number"},
      {"report", R"({"verify": "stands"})", "attribute 'report': verify is not an object"},
      {"report", R"({"closed_loop": [1]})", "attribute 'report': closed_loop is not an object"},
      {"report", R"({"ik": {}, "input": {}, "timing_s": {"verify": null}, "verify": {}, "closed_loop": {}})", ""},
      {"report", "[1, 2]", "attribute 'report': not a JSON object"},
      {"report", "{\"verdict\": \"\xff\xfe\"}", "attribute 'report': not valid JSON (at byte"},
      {"report", "{\"ik\": ", "attribute 'report': not valid JSON (at byte 8)"},
      {"parameters", R"({"friction": "high"})", "attribute 'parameters': friction is not a number"},
      {"parameters", R"({"margin": null})", "attribute 'parameters': margin is not a number"},
      {"parameters", R"({"modification": 1})", "attribute 'parameters': modification is not a string"},
      {"parameters", R"({"distribution": null})", "attribute 'parameters': distribution is not a string"},
      {"parameters", R"({"friction": -0.5})", "attribute 'parameters': friction is out of range"},
      {"parameters", R"({"margin": 0, "friction": 0.5, "modification": "paper"})", ""},
      {"parameters", "\x01\x02", "attribute 'parameters': not valid JSON"},
  };
  int k = 0;
  for (const JsonCase& c : cases) {
    SCOPED_TRACE(c.text);
    const std::string path =
        hostileCopy(tmp, seed, k++, [&](hid_t f) { return h5test::setStringAttr(f, "/", c.attr, c.text); });
    try {
      const tool::ReopenedClip r = tool::reopenClip(path, MRAC_MODELS_DIR "/asimo");
      EXPECT_TRUE(c.says.empty()) << "accepted";
      if (std::string(c.attr) == "report") EXPECT_TRUE(r.report.feasibility.ik_available);
    } catch (const std::runtime_error& e) {
      const std::string msg = e.what();
      EXPECT_FALSE(c.says.empty()) << msg;
      EXPECT_EQ(msg.rfind(path + ": ", 0), 0u) << msg;
      EXPECT_NE(msg.find(c.says), std::string::npos) << msg << "\nmissing: " << c.says;
      for (char bad : {'\xff', '\xfe', '\x01', '\x02'}) EXPECT_EQ(msg.find(bad), std::string::npos) << msg;
    }
  }
}

}  // namespace
}  // namespace mrac
