// Distances of pose descriptor rows, as hnswlib keeps its space_l2.h apart
// from its indexes (internal): quick bounds and sums over vector lanes (SSE,
// and AVX2 when the processor has it, chosen at run time; the build targets
// plain x86-64), the exact distance that answers are made of, and the
// nearest rows of several queries both ways. Pure functions; thread-safe.
#ifndef KINESPHERE_SEARCH_DISTANCE_H_
#define KINESPHERE_SEARCH_DISTANCE_H_

#include <cstddef>
#include <cstdint>
#include <vector>

namespace kinesphere::internal {

// Whether the squared distance of `a` and `b` (dim floats) is surely above
// `limit_squared`, quickly: a float sum over vector lanes (8 with AVX2,
// else 4), checked every 16 values, that passes the limit by a margin of
// 1e-4: far beyond its relative error (at most ~50 x 2^-24 for 153 values)
// and that of the exact computations it stands in for (a float sum in
// order, ~160 x 2^-24; a double sum), so that a row it rules out they rule
// out too. False when unsure.
bool SurelyFartherThan(const float* a, const float* b, int dim,
                       double limit_squared);
// The same for n rows at once: `maybe` gets the indices (into rows) of
// those not surely farther from `q`, in order.
void RowsNotSurelyFarther(const float* q, int dim, double limit_squared,
                          const float* const* rows, std::size_t n,
                          std::vector<std::uint32_t>* maybe);
// The same for n consecutive rows from `block`.
void BlockRowsNotSurelyFarther(const float* q, int dim, double limit_squared,
                               const float* block, std::size_t n,
                               std::vector<std::uint32_t>* maybe);
// The squared distance of `a` and `b` (dim floats) as a float sum in
// vector lanes (8 with AVX2, else 4), in no particular order: within a
// relative 1e-5 of the exact value (n non-negative terms summed in any
// order err by at most (n - 1) x 2^-24 relatively; 153 values: 9e-6).
// For ranking candidates quickly before an exact computation.
float FastSquaredDistance(const float* a, const float* b, int dim);
// The relative margin by which FastSquaredDistance values are compared so
// that the exact order is kept: ten times its error.
inline constexpr double kFastDistanceMargin = 1e-4;

// The distance of two rows of dim floats (descriptor.h MaskedDistance):
// for two whole rows the plain distance summed in double in order, else
// over the bones both have, normalised (+infinity with none in common).
// What match counts and similar's scores are made of. The fast bounds and
// sums above are plain L2: only for two whole rows (WholeRow).
double RowDistance(const float* a, const float* b, int dim);

// A query's nearest row.
struct NearestRow {
  std::int64_t id = 0;  // ids[r] of the row
  double distance = 0;  // RowDistance
};
// For each query (dim floats) its nearest of `rows` (the first of equals,
// in row order; ids[r] is row r's key-frame) and for each row its nearest
// query, by RowDistance: exactly what comparing every pair by RowDistance
// gives. Every pair is compared by FastSquaredDistance first (several
// times quicker), and RowDistance computed only for the pairs within its
// margin of a minimum, which the exact minima always are (a pair with a
// partial row or query is computed exactly at once). rows and query not
// empty; `fast` is scratch.
void NearestBothWays(const std::vector<const float*>& rows,
                     const std::vector<std::int64_t>& ids,
                     const std::vector<const float*>& query, int dim,
                     std::vector<float>* fast, std::vector<NearestRow>* best,
                     std::vector<double>* back);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SEARCH_DISTANCE_H_
