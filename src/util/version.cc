#include "kinesphere/version.h"

// Set by CMakeLists.txt from project(VERSION ...).
#ifndef KINESPHERE_VERSION
#error "KINESPHERE_VERSION must be defined by the build"
#endif

namespace kinesphere {

std::string_view Version() { return KINESPHERE_VERSION; }

}  // namespace kinesphere
