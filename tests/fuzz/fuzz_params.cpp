// libFuzzer harness: the --params JSON reader of `mrac run` / `mrac batch` (tool/run_settings.hpp,
// applyParamsText) on a subcommand carrying the run flags, then the settings it makes (pipeline
// options, clip read options, the parameters JSON recorded in outputs). ParamsError is the expected
// answer to bad input; anything else is a finding.
#include <cstdint>
#include <string>

#include "run_settings.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  CLI::App app{"fuzz"};
  CLI::App* sub = app.add_subcommand("run", "run");
  mrac::tool::RunSettings s;
  mrac::tool::addRunFlags(sub, s);
  try {
    mrac::tool::applyParamsText(sub, s, text, "fuzz.json");
  } catch (const mrac::tool::ParamsError&) {
    return 0;
  }
  (void)mrac::tool::pipelineOptions(s);
  (void)mrac::tool::clipReadOptions(s);
  (void)mrac::tool::settingsJson(s);
  return 0;
}
