// libFuzzer harness: a recording map and the recording it maps, as `delta-sim identify REC.csv
// --recording MAP.json` reads them: the map's schema and rules (distinct columns, units, rates),
// then the recording row by row (counters unwrapped, steps no joint makes, stamps, the grid) and
// the fit. The input is the map's JSON, a line "%%", then the CSV. Bad input must end in
// InputError (or RunError); anything else is a bug.
//   bash scripts/fuzz.sh 600 recording
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "delta/commands/identify_command.hpp"
#include "delta/errors.hpp"
#include "delta/identify/identify.hpp"

namespace {

// The files the readers open, one pair per process (libFuzzer's -jobs run several).
const std::filesystem::path& folder() {
  static const std::filesystem::path path = [] {
    std::filesystem::path p = std::filesystem::temp_directory_path() / ("delta_sim_fuzz_recording_" + std::to_string(getpid()));
    std::filesystem::create_directories(p);
    return p;
  }();
  return path;
}

void write(const std::filesystem::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out << text;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::size_t split = text.find("\n%%\n");
  const std::filesystem::path map_file = folder() / "map.json", csv_file = folder() / "rec.csv";
  write(map_file, text.substr(0, split));
  write(csv_file, split == std::string::npos ? std::string() : text.substr(split + 4));
  try {
    delta::LogReadOptions options;
    options.recording = std::make_shared<const delta::RecordingMap>(delta::read_recording_map(map_file));
    options.differentiator = {3, 2};
    options.minimum_samples = 4;
    options.torque_hold_s = 0.001;
    const delta::IdentificationLog log(csv_file, options);
    delta::Mechanism mechanism;
    mechanism.geometry = delta::make_geometry(delta::GeometryParameters{});
    delta::identify(delta::StreamingRegression({&log}, mechanism, false), mechanism, delta::IdentifyOptions{});
  } catch (const delta::InputError&) {
  } catch (const delta::RunError&) {
  }
  return 0;
}
