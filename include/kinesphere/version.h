// The version of this Kinesphere build (the CMake project version).
#ifndef KINESPHERE_VERSION_H_
#define KINESPHERE_VERSION_H_

#include <string_view>

namespace kinesphere {

// "MAJOR.MINOR.PATCH", e.g. "0.1.0": what the programs' --version prints.
std::string_view Version();

}  // namespace kinesphere

#endif  // KINESPHERE_VERSION_H_
