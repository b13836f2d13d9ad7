// Test helper (header-only, not library code): runs a shell command and
// collects its exit code and output, for the command-line tests of app/.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <memory>
#include <string>

namespace omnimerge::app::testing {

struct Outcome {
  int code;
  std::string out;  // stdout + stderr
};

inline Outcome Exec(const std::string& command) {
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen((command + " 2>&1").c_str(), "r"), pclose);
  std::string out;
  std::array<char, 4096> buf{};
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe.get())) > 0) out.append(buf.data(), n);
  const int status = pclose(pipe.release());
  return {WEXITSTATUS(status), out};
}

}  // namespace omnimerge::app::testing
