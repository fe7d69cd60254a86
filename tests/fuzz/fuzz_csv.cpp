// libFuzzer harness: CSV input as `delta-sim identify` reads it, through the whole pipeline
// (columns, finite check, time order and spacing, the Savitzky–Golay differentiator, the
// regressor and the Ceres fits, streamed and in memory), and as the trajectory/torque tables of a config read it.
// Bad input must end in InputError (or RunError); anything else is a bug.
//   bash scripts/fuzz.sh 600
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "delta/io/csv.hpp"
#include "delta/errors.hpp"
#include "delta/identify/identify.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const auto [required, optional] = delta::identification_log_columns();
  for (const bool estimate : {false, true}) {
    try {
      std::istringstream in(text);
      const delta::CsvTable table = delta::read_csv(in, "fuzz.csv", required, optional);
      delta::LogReadOptions options;
      options.estimate_derivatives = estimate;
      options.differentiator = {3, 2};
      options.minimum_samples = 4;
      // The streaming fit (what identify runs) and the in-memory one (--loss, plots).
      const delta::IdentificationLog log(table, options);
      delta::Mechanism mechanism;
      mechanism.geometry = delta::make_geometry(delta::GeometryParameters{});
      delta::IdentifyOptions identify_options;
      identify_options.friction = estimate;
      delta::identify(delta::StreamingRegression({&log}, mechanism, estimate), mechanism, identify_options);
      delta::identify(log.collect(), mechanism, identify_options);
    } catch (const delta::InputError&) {
    } catch (const delta::RunError&) {
    }
  }
  try {
    std::istringstream in(text);
    const delta::CsvTable table = delta::read_csv(in, "fuzz.csv", {"t", "x", "y", "z"});
    delta::require_increasing(table, "t");
  } catch (const delta::InputError&) {
  }
  return 0;
}
