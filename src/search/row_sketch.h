// A compact copy of a set of rows for ruling rows out without reading
// them: the first kDims values of every row, one byte each, 64 bytes a row
// (one cache line). Made for the rows of an index kept in memory
// (IndexedRows, searcher.h): match counting skips the full row (612 bytes
// for 153 floats) of a row whose sketch is already too far. (Tried in the
// k-d forest's leaves too: against the 200th neighbor's distance, the
// bound of 64 of 153 values ruled out 4% of the leaves, too few to pay.)
//
// Value v of dimension j is code c = round((v - low[j]) / step[j]) in
// 0..255, and |v - (low[j] + c * step[j])| <= slack[j], measured on the
// rows themselves (plus float rounding). So for each dimension
// max(|q_j - (low[j] + c * step[j])| - slack[j], 0) <= |q_j - v_j|, and the
// sum of their squares (LowerBound) is a lower bound of the row's squared
// distance over its first dims() values, hence over all of them, within
// float rounding (a relative 1e-5 at most; callers compare with a margin
// of kMargin, ten times that).
#ifndef KINESPHERE_SEARCH_ROW_SKETCH_H_
#define KINESPHERE_SEARCH_ROW_SKETCH_H_

#include <cstddef>
#include <cstdint>
#include <vector>

namespace kinesphere::internal {

class RowSketch {
 public:
  static constexpr int kDims = 64;
  // What a bound must pass a limit by, relatively, to rule a row out.
  static constexpr double kMargin = 1e-4;

  // Sketches n rows of dim floats (row-major). Empty (dims() 0) when n or
  // dim is 0 or a value in the sketched dimensions is not finite. Not
  // thread-safe; the sketch is immutable afterwards (reads from any number
  // of threads).
  void Make(const float* values, std::size_t n, int dim);

  int dims() const { return dims_; }  // min(kDims, dim), or 0: none
  std::size_t rows() const { return rows_; }

  // A query as the sketch reads it: its first dims() values, zero-padded.
  struct Query {
    alignas(32) float v[kDims];
  };
  Query Prepare(const float* q) const;

  // The lower bound of row r's squared distance to q (see above), by the
  // best kernel of this processor, or a given one (tests: each kernel that
  // the processor can run; kAvx2 and kSse2 only on x86-64).
  enum class Kernel { kBest, kAvx2, kSse2, kPortable };
  float LowerBound(const Query& q, std::size_t r,
                   Kernel kernel = Kernel::kBest) const;
  static bool CanRun(Kernel kernel);

  // Of the n rows `which`, the positions (into which) of those whose bound
  // is not above limit_squared * (1 + kMargin), in order: a row left out
  // is farther than sqrt(limit_squared) in any float or double sum of its
  // squared differences. All n when the sketch is empty.
  void NotSurelyFarther(const Query& q, double limit_squared,
                        const std::uint32_t* which, std::size_t n,
                        std::vector<std::uint32_t>* maybe) const;

  // Per dimension (kDims each; the unused ones 0).
  const std::vector<float>& low() const { return low_; }
  const std::vector<float>& step() const { return step_; }
  const std::vector<float>& slack() const { return slack_; }
  const std::uint8_t* row(std::size_t r) const { return codes_ + r * kDims; }

 private:
  int dims_ = 0;
  std::size_t rows_ = 0;
  std::vector<float> low_, step_, slack_;
  std::vector<std::uint8_t> storage_;  // holds codes_, 64-byte aligned
  const std::uint8_t* codes_ = nullptr;
};

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SEARCH_ROW_SKETCH_H_
