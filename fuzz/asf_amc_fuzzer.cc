// libFuzzer target: one input is an ASF skeleton and an AMC motion, joined
// by kSeparator (scripts/fuzz.sh joins the fixture pairs so); an input
// without it is the ASF with an empty AMC.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz_common.h"

namespace {
constexpr std::string_view kSeparator = "\n#--AMC--\n";
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size) {
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  const std::size_t cut = in.find(kSeparator);
  const std::string_view asf = in.substr(0, cut);
  const std::string_view amc = cut == std::string_view::npos
                                   ? std::string_view()
                                   : in.substr(cut + kSeparator.size());
  kinesphere::fuzz::ReadAndBuild("fuzz.amc", amc,
                                 {{"fuzz.asf", std::string(asf)}});
  return 0;
}
