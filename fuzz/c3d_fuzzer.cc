// libFuzzer target: one input is one .c3d file.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size) {
  kinesphere::fuzz::ReadAndBuild(
      "fuzz.c3d", std::string_view(reinterpret_cast<const char*>(data), size));
  return 0;
}
