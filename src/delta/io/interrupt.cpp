#include "delta/io/interrupt.hpp"

#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>

#include "delta/errors.hpp"

namespace delta {

namespace {

std::atomic<int> g_interrupt{0};  // see the header: a handler can reach nothing but a global
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs a lock-free flag");

extern "C" void record_signal(int signal_number) {
  int expected = 0;
  g_interrupt.compare_exchange_strong(expected, signal_number);
}

// The lines the stop-at-once handler writes, made before any signal (a handler may only write).
char g_sigint_line[160], g_sigterm_line[160];
std::size_t g_sigint_length = 0, g_sigterm_length = 0;

extern "C" void stop_at_once(int signal_number) {
  if (signal_number == SIGINT) {
    (void)!::write(STDERR_FILENO, g_sigint_line, g_sigint_length);
  } else {
    (void)!::write(STDERR_FILENO, g_sigterm_line, g_sigterm_length);
  }
  ::_exit(128 + signal_number);
}

std::size_t make_line(char* buffer, std::size_t size, const std::string& command, const char* signal) {
  const int length = std::snprintf(buffer, size, "delta-sim %s: interrupted by %s; nothing written\n", command.c_str(), signal);
  return length < 0 ? 0 : std::min(static_cast<std::size_t>(length), size - 1);
}

}  // namespace

void install_stop_at_once_handlers(const std::string& command) {
  g_sigint_length = make_line(g_sigint_line, sizeof g_sigint_line, command, "SIGINT");
  g_sigterm_length = make_line(g_sigterm_line, sizeof g_sigterm_line, command, "SIGTERM");
  struct sigaction action {};
  action.sa_handler = stop_at_once;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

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
