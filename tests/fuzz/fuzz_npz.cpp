// libFuzzer harness: .npz bytes → NpzArchive::fromBytes, every member decoded (NpzArchive::array),
// then read as an SMPL-family body model (readSmplModel) and as an AMASS motion through a small
// fixed model (readSmplMotion + smplSkeleton) (docs/robustness.md). A MocapError is the expected
// answer to bad input; anything else (another exception, a sanitizer report, an allocation past
// libFuzzer's RSS limit, or a result that breaks the invariants: element counts against the shape,
// a skeleton that fails validateSkeletonMotion) is a finding. MRAC_FUZZ_VERBOSE=1
// build/tests/replay_npz FILE prints what was read or refused.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "mrac/formats/npz_reader.hpp"
#include "mrac/formats/smpl_reader.hpp"

namespace {

// 22 body joints, two shape components, rest joints a stick figure.
const mrac::formats::SmplModel& model() {
  static const mrac::formats::SmplModel m = [] {
    mrac::formats::SmplModel x;
    x.source = "fuzz model";
    x.family = "SMPL-family";
    x.parents = mrac::formats::smplBodyParents();
    x.names = mrac::formats::smplBodyJointNames();
    x.num_vertices = 22;
    x.num_shapes = 2;
    x.joint_template = Eigen::MatrixXd::Zero(22, 3);
    for (int j = 1; j < 22; ++j) x.joint_template.row(j) = x.joint_template.row(x.parents[static_cast<size_t>(j)]);
    for (int j = 1; j < 22; ++j) x.joint_template(j, j % 3) += 0.1;
    x.joint_shapedirs = Eigen::MatrixXd::Constant(66, 2, 0.01);
    return x;
  }();
  return m;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const bool verbose = std::getenv("MRAC_FUZZ_VERBOSE") != nullptr;
  mrac::formats::NpzReadOptions o;
  o.max_member_bytes = std::size_t{16} << 20;  // 128 MB as doubles at most: within libFuzzer's RSS limit
  mrac::formats::NpzArchive a;
  try {
    a = mrac::formats::NpzArchive::fromBytes(std::string(reinterpret_cast<const char*>(data), size), "fuzz.npz", o);
  } catch (const mrac::MocapError& e) {
    if (verbose) std::fprintf(stderr, "  refused: %s\n", e.what());
    return 0;
  }
  for (const std::string& name : a.names()) {
    try {
      const mrac::formats::NpyArray x = a.array(name);
      if (x.numeric() ? x.numbers.size() != x.size() || !x.strings.empty()
                      : x.strings.size() != x.size() || !x.numbers.empty())
        std::abort();
      if (verbose) std::fprintf(stderr, "  %s: %s %s\n", name.c_str(), x.descr.c_str(), x.shapeText().c_str());
    } catch (const mrac::MocapError& e) {
      if (verbose) std::fprintf(stderr, "  %s refused: %s\n", name.c_str(), e.what());
    }
  }
  try {
    const mrac::formats::SmplModel m = mrac::formats::readSmplModel(a);
    if (m.jointCount() < 22 || m.names.size() != m.parents.size() || m.joint_template.rows() != m.jointCount() ||
        m.joint_shapedirs.rows() != 3 * m.jointCount() || m.joint_shapedirs.cols() != m.num_shapes)
      std::abort();
    if (verbose) std::fprintf(stderr, "  model: %s, %d joints\n", m.family.c_str(), m.jointCount());
  } catch (const mrac::MocapError& e) {
    if (verbose) std::fprintf(stderr, "  not a model: %s\n", e.what());
  }
  try {
    const mrac::formats::SmplMotion s = mrac::formats::readSmplMotion(a, model());
    const mrac::SkeletonMotion sk = mrac::formats::smplSkeleton(model(), s);  // validated inside
    if (sk.num_frames != s.num_frames || sk.jointCount() != 22) std::abort();
    if (verbose) std::fprintf(stderr, "  motion: %d frames at %g Hz (%s)\n", s.num_frames, s.rate, s.layout.c_str());
  } catch (const mrac::MocapError& e) {
    if (verbose) std::fprintf(stderr, "  not a motion: %s\n", e.what());
  }
  return 0;
}
