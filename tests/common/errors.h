// The message of the InputError a call throws, or "(no error)": the bad-input tests of every
// folder assert on it.
#pragma once

#include <functional>
#include <string>

#include "core/error.h"

namespace sprawl::test {

inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace sprawl::test
