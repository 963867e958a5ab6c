// kinesphere-serve's phrase search pages (issue 21 §3): the form on a
// performance's page that asks for a stretch of it (from/to, seconds), and
// the page of the phrases found, each with the matched part of its volume
// curve and its figures. Pure functions from plain values (the answer and
// the curves are read by serve/handlers.cc); escaping as pages.h.
#ifndef KINESPHERE_SERVE_PHRASE_PAGE_H_
#define KINESPHERE_SERVE_PHRASE_PAGE_H_

#include <cstdint>
#include <string>
#include <vector>

#include "kinesphere/phrase_search.h"
#include "serve/pages.h"

namespace kinesphere::internal {

// A stretch of a take's volume curve: frames [first, first + size) at fps
// (litres, NaN where there is none).
struct CurveSlice {
  int first = 0;
  double fps = 0;
  std::vector<double> volume_l;
};
// The part of `volume_l` (a whole take's curve at `fps`) from `from_s` to
// `to_s` with `pad_s` more on each side, clipped to the take.
CurveSlice SliceOf(const std::vector<double>& volume_l, double fps,
                   double from_s, double to_s, double pad_s);

// The form asking for a phrase of performance `id` (which lasts
// `duration_s`), prefilled with `from_s`..`to_s`.
std::string PhraseFormSection(const PageContext& c, std::int64_t id,
                              double duration_s, double from_s, double to_s);

struct PhraseResultView {
  PhraseMatch match;
  CurveSlice curve;  // its curve about the match
  // The stick figure (KeyframeFigureSvg) of its selected key-frame nearest
  // the middle of the match, when one lies in it ("" for none), and when.
  std::string figure_svg;
  double figure_time_s = 0;
};
// The answer's page; `query` is the query's curve about its window (and
// its figure); `results` one per match of `answer`.
// Without a window asked (no from/to), `answer` is empty and the page is
// the form alone (`duration_s` of the query take).
std::string PhrasePage(const PageContext& c, std::int64_t id,
                       const std::string& path, double duration_s,
                       const PhraseAnswer* answer, const PhraseOptions& options,
                       const PhraseResultView& query,
                       const std::vector<PhraseResultView>& results, int max_n);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SERVE_PHRASE_PAGE_H_
