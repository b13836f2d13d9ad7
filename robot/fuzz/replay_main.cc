// The corpus replay of a fuzz target: the same LLVMFuzzerTestOneInput, built
// with the project's own compiler (no libFuzzer) and run by `make test` over
// every file of the target's corpus, <layer>/fuzz/corpus/<name>/ (the seeds
// and the inputs `make fuzz` found new coverage with, merged). Under
// `make test SAN=1` it runs with ASan + UBSan, so what a fuzz run once
// reached is checked again on every change. A target that traps or a
// sanitizer report ends the process with the failing input named on stderr.
//
//   <target>_replay DIR_OR_FILE...
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "robot/file_io.h"

using omnimerge::ReadFileBytes;
using omnimerge::Result;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace {

// The input being run, for the signal handler (async-signal-safe write only).
char g_current[4096] = "";

void OnFatalSignal(int sig) {
  const char head[] = "fuzz replay: crashed on input ";
  (void)!write(STDERR_FILENO, head, sizeof head - 1);
  (void)!write(STDERR_FILENO, g_current, std::strlen(g_current));
  (void)!write(STDERR_FILENO, "\n", 1);
  signal(sig, SIG_DFL);
  raise(sig);
}

}  // namespace

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s DIR_OR_FILE...\n", argv[0]);
    return 2;
  }
  std::vector<fs::path> inputs;
  for (int i = 1; i < argc; ++i) {
    std::error_code ec;
    if (fs::is_directory(argv[i], ec)) {
      for (const auto& e : fs::directory_iterator(argv[i], ec)) {
        if (e.is_regular_file()) inputs.push_back(e.path());
      }
    } else if (fs::is_regular_file(argv[i], ec)) {
      inputs.emplace_back(argv[i]);
    }
    if (ec) {
      std::fprintf(stderr, "fuzz replay: %s: %s\n", argv[i], ec.message().c_str());
      return 2;
    }
  }
  if (inputs.empty()) {
    std::fprintf(stderr, "fuzz replay: no input files in the arguments given\n");
    return 2;
  }
  std::sort(inputs.begin(), inputs.end());  // the same order on every run
  for (int sig : {SIGILL, SIGABRT, SIGSEGV, SIGFPE, SIGBUS}) signal(sig, OnFatalSignal);

  const auto start = std::chrono::steady_clock::now();
  size_t bytes = 0;
  for (const fs::path& p : inputs) {
    std::snprintf(g_current, sizeof g_current, "%s", p.c_str());
    const Result<std::vector<uint8_t>> data = ReadFileBytes(p.string());
    if (!data.ok()) {
      std::fprintf(stderr, "fuzz replay: %s\n", data.status().message().c_str());
      return 2;
    }
    // A buffer of exactly the input's size, as libFuzzer hands it (ASan then
    // sees a read one byte past the end).
    static const uint8_t none = 0;  // a valid pointer for an empty input, as libFuzzer gives
    LLVMFuzzerTestOneInput(data->empty() ? &none : data->data(), data->size());
    bytes += data->size();
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("fuzz replay: %zu inputs (%zu bytes) in %.2f s, none failed\n", inputs.size(), bytes, s);
  return 0;
}
