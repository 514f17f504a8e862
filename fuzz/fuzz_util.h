// libFuzzer targets of the readers (issue 15; scripts/fuzz.sh runs them). The contract under
// test: any input either reads or throws sprawl::InputError. Anything else escaping (another
// exception, a crash, a leak, a sanitizer report, a timeout) is a finding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "core/error.h"

#define SPRAWL_FUZZ_TARGET(body)                                                      \
  extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) { \
    const std::string text(reinterpret_cast<const char*>(data), size);                \
    try {                                                                             \
      body                                                                            \
    } catch (const sprawl::InputError&) {                                             \
    }                                                                                 \
    return 0;                                                                         \
  }
