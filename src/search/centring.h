// Per-take centring (internal; issue 21 §1): a performer's constant posture
// (a stoop, a lean, arms held low) moves every descriptor of a take the
// same way; subtracting the take mean m (pose_track.h: the mean of its 10
// fps rows) removes it. The centred descriptor of a key-frame is D(kf) - m
// of its own take; a query from a file or a catalog take is centred with
// its own take's mean, a single pose (--pose-json) has no take and is not.
//
// Only the context form of version 2 is centred. A searched set is centred
// only when every searchable performance has a mean (a catalog indexed
// before schema 9 has none until kinesphere-index re-indexes it).
#ifndef KINESPHERE_SEARCH_CENTRING_H_
#define KINESPHERE_SEARCH_CENTRING_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/descriptor.h"
#include "kinesphere/status.h"

namespace kinesphere::internal {

// to = from - mean (kDescriptorDim floats each) over the bones `from` has:
// a missing bone (descriptor.h: its three values 0) stays 0, and a present
// bone equal to the mean becomes 1e-30 in its first value, so that the
// centred row keeps its bone mask. `to` may be `from`.
void CentrePresent(const float* mean, const float* from, float* to);

// `*d` - `mean` as CentrePresent (both kDescriptorDim values; else
// InvalidArgument).
Status Centre(const std::vector<float>& mean, std::vector<float>* d);

// Every row of `set` (context descriptors) minus its performance's take
// mean; rows of performances without a mean are dropped.
Status CentreRows(Catalog& cat, Catalog::DescriptorSet* set);

// Whether a search of descriptor `version` can be centred: the empty
// string when every searchable performance has a take mean, else the note
// that says why not (how many have none, and to re-run kinesphere-index).
Result<std::string> CentringUnavailable(Catalog& cat, int version);

// Whether a query whose take has `mean` (empty: none stored) is centred in
// a search of descriptor `version`: not when `uncentred` (asked), else
// when it has a mean and CentringUnavailable is empty; a note in `notes`
// says why not otherwise.
Result<bool> ShouldCentre(Catalog& cat, bool uncentred, int version,
                          const std::vector<float>& mean,
                          std::vector<std::string>* notes);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SEARCH_CENTRING_H_
