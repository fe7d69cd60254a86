// libFuzzer harness: a config document plus `--set` overrides, through the loader (schema
// validation, every value check, the physical checks of the scenario) and, when it loads,
// a few control ticks of the simulation. Input: lines starting with "#set " are overrides
// (KEY=VALUE), the rest is the JSON document. Bad input must end in InputError (or a failed
// run); anything else (another exception, a sanitizer report) is a bug.
//   bash scripts/fuzz.sh 600
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "delta/commands/config.hpp"
#include "delta/errors.hpp"
#include "delta/loop/simulation.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  std::string document_text;
  std::vector<std::string> overrides;
  std::istringstream lines(input);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("#set ", 0) == 0) {
      overrides.push_back(line.substr(5));
    } else {
      document_text += line + "\n";
    }
  }
  try {
    nlohmann::json document = delta::parse_json_text(document_text, "fuzz.json");
    if (!document.is_object()) return 0;
    for (const std::string& assignment : overrides) delta::apply_override(document, assignment);
    delta::LoadedConfig config = delta::read_config(document, "fuzz.json", "/nonexistent");
    delta::Scenario& scenario = config.scenario;
    scenario.duration_s = std::min(scenario.duration_s, 20 * scenario.controller.period_s);
    delta::check_scenario(scenario);
    delta::simulate(scenario, nullptr);
  } catch (const delta::InputError&) {
  } catch (const delta::RunError&) {
  }
  return 0;
}
