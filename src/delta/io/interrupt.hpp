#pragma once
// SIGINT and SIGTERM ask long work (a run, a sweep) to stop at a clean point: the end of the
// current control tick, with what was computed written out. The signal's number is kept in one
// process-wide flag, the only global in the library: a signal handler can reach nothing else.
#include <atomic>
#include <string>

namespace delta {

/// Installs the handlers (once per process). A second signal of the same kind kills as usual.
void install_interrupt_handlers();

/// For a command that writes its one output at the end (identify, excite, validate): SIGINT or
/// SIGTERM ends it at once, with the line "delta-sim COMMAND: interrupted by SIGINT; nothing
/// written" and exit 128 + signal. What it writes is written whole (a temporary and a rename), so
/// stopping anywhere leaves the previous output as it was.
void install_stop_at_once_handlers(const std::string& command);

/// The flag: 0, or the number of the first signal that asked to stop.
const std::atomic<int>& interrupt_flag();

/// Sets the flag as a signal would (tests; a sweep stopping its workers).
void request_interrupt(int signal_number);

/// Throws Interrupted("<what>: interrupted by SIGINT; nothing written") if the flag is set.
void throw_if_interrupted(const std::string& what);

/// "SIGINT", "SIGTERM", else "signal N".
std::string signal_name(int signal_number);

}  // namespace delta
