// mrac formats: the input formats `run`, `batch` and `inspect` take (formats::clipFormats), with what
// each needs, and the skeleton naming tables of retargeting (skeletonNamings) with each landmark's joint.
#include <cstdio>
#include <string>

#include "commands.hpp"
#include "mrac/formats/clip_reader.hpp"
#include "mrac/mocap/retarget.hpp"

namespace mrac::tool {

namespace {
int run_formats() {
  std::printf("input formats (mrac run, batch and inspect take a clip by its extension, ignoring case):\n");
  for (const formats::ClipFormat& f : formats::clipFormats())
    std::printf("  %-5s %s\n        needs:  %s\n        naming: %s\n", f.extension, f.name, f.needs, f.naming);
  std::printf(
      "\nskeleton naming tables (the one finding the most landmarks is used, the first on a tie; names match "
      "ignoring case\nand a namespace prefix; --skeleton-map FILE overrides: docs/mocap.md):\n");
  for (const SkeletonNaming& t : skeletonNamings()) {
    std::printf("  %-22s %s\n", t.name, t.source);
    std::string joints;
    for (int l = 0; l < kLandmarkCount; ++l)
      joints += std::string(l ? " " : "") + landmarkName(static_cast<Landmark>(l)) + "=" +
                (t.joints[static_cast<size_t>(l)] ? t.joints[static_cast<size_t>(l)] : "-");
    std::printf("  %-22s %s\n", "", joints.c_str());
  }
  std::string landmarks;
  for (int l = 0; l < kLandmarkCount; ++l)
    landmarks += std::string(l ? ", " : "") + landmarkName(static_cast<Landmark>(l));
  std::printf("\nlandmarks (the keys of a skeleton map; every one but head needs a joint): %s\n", landmarks.c_str());
  return kOk;
}
}  // namespace

void setup_formats(CLI::App& app, int& exit_code) {
  CLI::App* sub =
      app.add_subcommand("formats", "List the input formats (BVH, ASF/AMC, C3D) and the skeleton naming tables");
  sub->footer(
      "A skeleton no table names takes a skeleton map: --skeleton-map FILE, a JSON object landmark -> joint name\n"
      "or list of names (docs/mocap.md). mrac inspect CLIP shows the table a clip matches and each landmark's joint.");
  sub->callback([&exit_code]() { exit_code = run_formats(); });
}

}  // namespace mrac::tool
