// libFuzzer harness: AMC text → readAmcString for a fixed CMU-style skeleton (docs/robustness.md).
// The skeleton is built here (CMU's 30 bone names and dofs, made-up directions and lengths), so the
// CMU AMC clips of the corpus are meaningful seeds and a regression input replays the same way
// everywhere. A MocapError is the expected answer to bad input; anything else is a finding.
#include <cstdint>
#include <string>
#include <vector>

#include "mrac/formats/asf_amc_reader.hpp"

namespace {

struct BoneSpec {
  const char* name;
  const char* parent;
  const char* dofs;  // "" = none
  const char* dir;
};

const mrac::formats::AsfSkeleton& skeleton() {
  static const mrac::formats::AsfSkeleton sk = [] {
    static const BoneSpec bones[] = {
        {"lhipjoint", "root", "", "1 -1 0"},
        {"lfemur", "lhipjoint", "rx ry rz", "0 -1 0"},
        {"ltibia", "lfemur", "rx", "0 -1 0"},
        {"lfoot", "ltibia", "rx rz", "0 0 1"},
        {"ltoes", "lfoot", "rx", "0 0 1"},
        {"rhipjoint", "root", "", "-1 -1 0"},
        {"rfemur", "rhipjoint", "rx ry rz", "0 -1 0"},
        {"rtibia", "rfemur", "rx", "0 -1 0"},
        {"rfoot", "rtibia", "rx rz", "0 0 1"},
        {"rtoes", "rfoot", "rx", "0 0 1"},
        {"lowerback", "root", "rx ry rz", "0 1 0"},
        {"upperback", "lowerback", "rx ry rz", "0 1 0"},
        {"thorax", "upperback", "rx ry rz", "0 1 0"},
        {"lowerneck", "thorax", "rx ry rz", "0 1 0"},
        {"upperneck", "lowerneck", "rx ry rz", "0 1 0"},
        {"head", "upperneck", "rx ry rz", "0 1 0"},
        {"lclavicle", "thorax", "ry rz", "1 0 0"},
        {"lhumerus", "lclavicle", "rx ry rz", "1 0 0"},
        {"lradius", "lhumerus", "rx", "1 0 0"},
        {"lwrist", "lradius", "ry", "1 0 0"},
        {"lhand", "lwrist", "rx rz", "1 0 0"},
        {"lfingers", "lhand", "rx", "1 0 0"},
        {"lthumb", "lwrist", "rx rz", "1 0 1"},
        {"rclavicle", "thorax", "ry rz", "-1 0 0"},
        {"rhumerus", "rclavicle", "rx ry rz", "-1 0 0"},
        {"rradius", "rhumerus", "rx", "-1 0 0"},
        {"rwrist", "rradius", "ry", "-1 0 0"},
        {"rhand", "rwrist", "rx rz", "-1 0 0"},
        {"rfingers", "rhand", "rx", "-1 0 0"},
        {"rthumb", "rwrist", "rx rz", "-1 0 1"},
    };
    std::string asf =
        ":version 1.10\n:name fuzz\n:units\n  mass 1.0\n  length 0.45\n  angle deg\n:root\n"
        "   order TX TY TZ RX RY RZ\n   axis XYZ\n   position 0 0 0\n   orientation 0 0 0\n:bonedata\n";
    int id = 1;
    for (const BoneSpec& b : bones) {
      asf += "  begin\n     id " + std::to_string(id++) + "\n     name " + b.name + "\n     direction " + b.dir +
             "\n     length 3\n     axis 0 0 20 XYZ\n";
      if (*b.dofs) asf += std::string("     dof ") + b.dofs + "\n";
      asf += "  end\n";
    }
    asf += ":hierarchy\n  begin\n";
    // One hierarchy line per parent, children in the table's order.
    std::vector<std::string> order{"root"};
    for (const BoneSpec& b : bones) order.push_back(b.name);
    for (const std::string& p : order) {
      std::string line;
      for (const BoneSpec& b : bones)
        if (p == b.parent) line += std::string(" ") + b.name;
      if (!line.empty()) asf += "    " + p + line + "\n";
    }
    asf += "  end\n";
    return mrac::formats::readAsfString(asf, "fuzz_skeleton.asf");
  }();
  return sk;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const mrac::formats::AsfSkeleton& sk = skeleton();
  const std::string text(reinterpret_cast<const char*>(data), size);
  mrac::formats::AsfAmcReadOptions o;
  o.skip_frames = size > 0 ? data[size - 1] % 3 : 0;
  mrac::SkeletonMotion m;
  try {
    m = mrac::formats::readAmcString(sk, text, "fuzz.amc", o);
  } catch (const mrac::MocapError&) {
    return 0;
  }
  mrac::validateSkeletonMotion(m);  // an uncaught exception (a finding) when the reader lied
  return 0;
}
