// Invariant checks that stay on in release builds.
//
// OM_CHECK is for bugs (a broken invariant inside the program). Anything a user,
// a file, a serial line or a sensor can cause is reported through Status instead.
#pragma once

#include <cstdio>
#include <cstdlib>

#define OM_CHECK(cond)                                                          \
  do {                                                                          \
    if (!(cond)) {                                                              \
      std::fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__,     \
                   #cond);                                                      \
      std::abort();                                                             \
    }                                                                           \
  } while (0)
