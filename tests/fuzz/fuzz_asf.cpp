// libFuzzer harness: ASF text → readAsfString → the SkeletonMotion joint tree (docs/robustness.md).
// A MocapError is the expected answer to bad input; anything else is a finding.
#include <cstdint>
#include <string>

#include "mrac/formats/asf_amc_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  mrac::SkeletonMotion m;
  try {
    const mrac::formats::AsfSkeleton sk = mrac::formats::readAsfString(text, "fuzz.asf");
    m = mrac::formats::asfSkeletonMotion(sk);
  } catch (const mrac::MocapError&) {
    return 0;
  }
  mrac::validateSkeletonMotion(m);  // an uncaught exception (a finding) when the reader lied
  return 0;
}
