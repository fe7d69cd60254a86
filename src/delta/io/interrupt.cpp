#include "delta/io/interrupt.hpp"

#include <csignal>

#include "delta/errors.hpp"

namespace delta {

namespace {

std::atomic<int> g_interrupt{0};  // see the header: a handler can reach nothing but a global
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs a lock-free flag");

extern "C" void record_signal(int signal_number) {
  int expected = 0;
  g_interrupt.compare_exchange_strong(expected, signal_number);
}

}  // namespace

void install_interrupt_handlers() {
  struct sigaction action {};
  action.sa_handler = record_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESETHAND;  // the next one takes the default action: Ctrl-C twice kills
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

const std::atomic<int>& interrupt_flag() { return g_interrupt; }

void request_interrupt(int signal_number) { record_signal(signal_number); }

void throw_if_interrupted(const std::string& what) {
  if (const int signal_number = g_interrupt.load(); signal_number != 0) {
    throw Interrupted(signal_number, what + ": interrupted by " + signal_name(signal_number) + "; nothing written");
  }
}

std::string signal_name(int signal_number) {
  if (signal_number == SIGINT) return "SIGINT";
  if (signal_number == SIGTERM) return "SIGTERM";
  if (signal_number <= 0) return "a stop request (the sweep is stopping)";
  return "signal " + std::to_string(signal_number);
}

}  // namespace delta
