#include "formats/unique_names.h"

#include <unordered_map>
#include <unordered_set>
#include <utility>

namespace kinesphere::internal {

std::size_t MakeNamesUnique(std::vector<std::string>* names,
                            std::size_t* lookups) {
  // The next k to try is kept per base name: a name once taken stays
  // taken, so no smaller k can become free again.
  std::unordered_set<std::string> taken;
  std::unordered_map<std::string, std::size_t> next_k;
  taken.reserve(names->size());
  std::size_t renamed = 0, looked = 0;
  for (std::string& name : *names) {
    ++looked;
    if (taken.count(name)) {
      ++renamed;
      std::size_t& k = next_k.emplace(name, 2).first->second;
      std::string candidate;
      do {
        candidate = name + "#" + std::to_string(k++);
        ++looked;
      } while (taken.count(candidate));
      name = std::move(candidate);
    }
    taken.insert(name);
  }
  if (lookups) *lookups = looked;
  return renamed;
}

}  // namespace kinesphere::internal
