#include "mrac/formats/clip_reader.hpp"

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include "mrac/formats/asf_amc_reader.hpp"
#include "mrac/formats/bvh_reader.hpp"
#include "mrac/formats/c3d_reader.hpp"
#include "mrac/formats/marker_skeleton.hpp"
#include "mrac/formats/regular_file.hpp"
#include "mrac/formats/smpl_reader.hpp"

namespace mrac::formats {

namespace fs = std::filesystem;

namespace {
std::string lowerExt(const std::string& path) {
  std::string e = fs::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}

// The readers without a skip option of their own (C3D, SMPL): frames dropped after reading.
void skipLeadingFrames(SkeletonMotion& m, int skip) {
  if (skip <= 0) return;
  if (skip >= m.num_frames)
    throw MocapError(
        m.source, 0,
        "skip_frames " + std::to_string(skip) + " drops every one of the " + std::to_string(m.num_frames) + " frames");
  m.keepFrames(skip, m.num_frames - skip);
}

// The readers that make their frames whole (C3D, SMPL): spilled once read.
void spillAll(SkeletonMotion& m, const ClipReadOptions& o) {
  if (!o.frame_spill) return;
  m.spill = o.frame_spill();
  m.spillFrames();
}
}  // namespace

const std::vector<ClipFormat>& clipFormats() {
  static const std::vector<ClipFormat> formats = {
      {".bvh", "BVH (Biovision hierarchy)",
       "any hierarchy, 0 to 6 channels per joint in any order; the length unit guessed from the skeleton's size "
       "(or --units); Y up, or Z up when only that leaves the skeleton upright",
       "any naming table (cgspeed DAZ and MotionBuilder, Mixamo, LAFAN1, Bandai-Namco, Xsens MVN), or "
       "--skeleton-map"},
      {".amc", "ASF/AMC (Acclaim, CMU)",
       "the ASF skeleton: --asf, else the only .asf in the clip's folder, else <subject>.asf or <subject>-*.asf "
       "(07_05.amc: 07.asf); the frame rate from --amc-rate (AMC files carry none, 120 Hz by default)",
       "cmu-asf, or --skeleton-map"},
      {".c3d", "C3D (marker trials)",
       "labelled 3-D markers of a Vicon plug-in-gait-like set (CMU labels too: docs/mocap.md has the table); "
       "int16 or float storage, Intel, DEC or MIPS; short gaps interpolated, analog data skipped; joint centres "
       "computed from the markers",
       "c3d-markers (joints named after the landmarks)"},
      {".npz", "AMASS / SMPL-family pose parameters (NumPy .npz)",
       "poses (or root_orient + pose_body), trans, betas, mocap_framerate (or mocap_frame_rate); stored or "
       "compressed; the joints through your own SMPL, SMPL-H or SMPL-X body model: --body-model FILE (mrac ships "
       "none: docs/mocap.md says where to get one); Z up",
       "smpl (pelvis, spine3, left_shoulder, left_wrist, left_hip, left_ankle, ...)"},
  };
  return formats;
}

bool isClipFile(const std::string& path) {
  const std::string e = lowerExt(path);
  for (const ClipFormat& f : clipFormats())
    if (e == f.extension) return true;
  return false;
}

std::string asfFor(const std::string& amc) {
  const fs::path dir = fs::path(amc).parent_path().empty() ? fs::path(".") : fs::path(amc).parent_path();
  std::vector<fs::path> asfs;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && lowerExt(e.path().string()) == ".asf") asfs.push_back(e.path());
  if (asfs.size() == 1) return asfs[0].string();
  // CMU naming: subject "07" of "07_05-walk.amc" → "07.asf" or "07-*.asf".
  const std::string stem = fs::path(amc).stem().string();
  const std::string subject = stem.substr(0, stem.find_first_of("_-"));
  std::vector<fs::path> match;
  for (const auto& p : asfs) {
    const std::string s = p.stem().string();
    if (s == subject || s.rfind(subject + "-", 0) == 0 || s.rfind(subject + "_", 0) == 0) match.push_back(p);
  }
  if (match.size() == 1) return match[0].string();
  throw std::runtime_error(amc + ": cannot tell which ASF skeleton goes with this AMC clip (" +
                           std::to_string(asfs.size()) + " .asf files beside it" +
                           (match.size() > 1 ? ", several for subject " + subject : std::string()) + "): pass --asf");
}

SkeletonMotion readClip(const std::string& path, const ClipReadOptions& o) {
  const std::string e = lowerExt(path);
  // A FIFO would block the open and a device never ends: refused before opening.
  if (const std::string why = notRegularFileReason(path); !why.empty()) throw std::runtime_error(path + ": " + why);
  if (e == ".bvh") {
    BvhReadOptions b;
    b.metres_per_unit = o.metres_per_unit;
    b.skip_frames = o.skip_frames;
    if (o.frame_spill) b.spill = o.frame_spill();
    return readBvhFile(path, b);
  }
  if (e == ".amc") {
    AsfAmcReadOptions a;
    a.metres_per_unit = o.metres_per_unit;
    a.skip_frames = o.skip_frames;
    a.rate = o.amc_rate;
    if (o.frame_spill) a.spill = o.frame_spill();
    const std::string asf = o.asf.empty() ? asfFor(path) : o.asf;
    if (const std::string why = notRegularFileReason(asf); !why.empty()) throw std::runtime_error(asf + ": " + why);
    return readAsfAmcFiles(asf, path, a);
  }
  if (e == ".c3d") {
    C3dReadOptions c;
    c.metres_per_unit = o.metres_per_unit;
    SkeletonMotion m = markerSkeleton(readC3dFile(path, c));
    skipLeadingFrames(m, o.skip_frames);
    spillAll(m, o);
    return m;
  }
  if (e == ".npz") {
    std::shared_ptr<const SmplModel> model = o.body_model_loaded;
    if (!model) {
      if (o.body_model.empty())
        throw std::runtime_error(path +
                                 ": an AMASS / SMPL-family motion needs its body model: --body-model FILE (the SMPL, "
                                 "SMPL-H or SMPL-X .npz of the model's website; docs/mocap.md)");
      if (const std::string why = notRegularFileReason(o.body_model); !why.empty())
        throw std::runtime_error(o.body_model + ": " + why);
      model = std::make_shared<const SmplModel>(readSmplModelFile(o.body_model));
    }
    SkeletonMotion m = readSmplMotionFile(path, *model, o.metres_per_unit);
    skipLeadingFrames(m, o.skip_frames);
    spillAll(m, o);
    return m;
  }
  throw std::runtime_error(path + ": not a mocap clip mrac reads (expected .bvh, .amc, .c3d or .npz)");
}

}  // namespace mrac::formats
