// Making point names unique (internal), in linear time.
#ifndef KINESPHERE_FORMATS_UNIQUE_NAMES_H_
#define KINESPHERE_FORMATS_UNIQUE_NAMES_H_

#include <cstddef>
#include <string>
#include <vector>

namespace kinesphere::internal {

// Renames, in order, every name of `names` already taken by an earlier one
// to the first "<name>#<k>" (k = 2, 3, ...) not taken yet: {A, A, A#2, A}
// becomes {A, A#2, A#2#2, A#3}. Returns how many were renamed.
//
// Linear in the number of names: each name that is looked up either is the
// one chosen or is taken and never looked up again for the same base, so
// the look-ups number at most twice the names. `*lookups` (optional) gets
// that number, for tests.
std::size_t MakeNamesUnique(std::vector<std::string>* names,
                            std::size_t* lookups = nullptr);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_FORMATS_UNIQUE_NAMES_H_
