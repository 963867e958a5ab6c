// Per-take centring (src/search/centring.h).
#include "search/centring.h"

#include <algorithm>
#include <map>
#include <utility>

namespace kinesphere::internal {

void CentrePresent(const float* mean, const float* from, float* to) {
  for (std::size_t a = 0; a < static_cast<std::size_t>(kDescriptorDim);
       a += 3) {
    const bool missing = from[a] == 0 && from[a + 1] == 0 && from[a + 2] == 0;
    for (std::size_t k = a; k < a + 3; ++k)
      to[k] = missing ? 0.f : from[k] - mean[k];
    // A present bone equal to the mean (a take of one pose held) is not
    // taken for a missing one: a value far below any distance stands in.
    if (!missing && to[a] == 0 && to[a + 1] == 0 && to[a + 2] == 0)
      to[a] = 1e-30f;
  }
}

Status Centre(const std::vector<float>& mean, std::vector<float>* d) {
  if (mean.size() != static_cast<std::size_t>(kDescriptorDim) ||
      d->size() != mean.size())
    return Status::InvalidArgument(
        "cannot centre a descriptor of " + std::to_string(d->size()) +
        " values with a take mean of " + std::to_string(mean.size()));
  CentrePresent(mean.data(), d->data(), d->data());
  return Status::Ok();
}

Status CentreRows(Catalog& cat, Catalog::DescriptorSet* set) {
  if (set->keyframe_ids.empty()) return Status::Ok();
  if (set->dim != kDescriptorDim)
    return Status::InvalidArgument(
        "only context descriptors are centred (these have " +
        std::to_string(set->dim) + " values)");
  // One performance's rows (a changed take, a match count): its mean alone.
  const bool one = std::all_of(
      set->performance_ids.begin(), set->performance_ids.end(),
      [&](std::int64_t p) { return p == set->performance_ids.front(); });
  Result<std::map<std::int64_t, std::vector<float>>> means =
      std::map<std::int64_t, std::vector<float>>();
  if (one) {
    Result<std::vector<float>> mean =
        cat.TakeMean(set->performance_ids.front());
    if (!mean.ok()) return mean.status();
    if (!mean->empty())
      (*means)[set->performance_ids.front()] = std::move(mean).value();
  } else {
    means = cat.TakeMeans();
    if (!means.ok()) return means.status();
  }
  const std::size_t d = static_cast<std::size_t>(kDescriptorDim);
  std::size_t kept = 0;
  for (std::size_t r = 0; r < set->keyframe_ids.size(); ++r) {
    auto m = means->find(set->performance_ids[r]);
    if (m == means->end()) continue;
    const float* from = set->values.data() + r * d;
    float* to = set->values.data() + kept * d;
    CentrePresent(m->second.data(), from, to);
    set->keyframe_ids[kept] = set->keyframe_ids[r];
    set->performance_ids[kept] = set->performance_ids[r];
    ++kept;
  }
  set->keyframe_ids.resize(kept);
  set->performance_ids.resize(kept);
  set->values.resize(kept * d);
  return Status::Ok();
}

Result<std::string> CentringUnavailable(Catalog& cat, int version) {
  if (version < 2) return std::string("version-1 descriptors are not centred");
  Result<int> missing = cat.PerformancesWithoutMeans(version);
  if (!missing.ok()) return missing.status();
  if (*missing == 0) return std::string();
  return std::to_string(*missing) +
         (*missing == 1 ? " performance has" : " performances have") +
         " no take mean (indexed before catalog schema 9): searched "
         "uncentred; re-run kinesphere-index to centre";
}

Result<bool> ShouldCentre(Catalog& cat, bool uncentred, int version,
                          const std::vector<float>& mean,
                          std::vector<std::string>* notes) {
  if (uncentred || version < 2) return false;
  if (mean.empty()) {
    notes->push_back(
        "the query's take has no mean stored (indexed before catalog schema "
        "9): searched uncentred; re-run kinesphere-index to centre");
    return false;
  }
  Result<std::string> why = CentringUnavailable(cat, version);
  if (!why.ok()) return why.status();
  if (!why->empty()) {
    notes->push_back(*why);
    return false;
  }
  return true;
}

}  // namespace kinesphere::internal
