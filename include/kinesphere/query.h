// Answers from the catalog, formatted for people (table) or programs (JSON,
// CSV). Units: litres, square metres, metres, seconds; frames 0-based.
#ifndef KINESPHERE_QUERY_H_
#define KINESPHERE_QUERY_H_

#include <optional>
#include <ostream>
#include <string>

#include "kinesphere/status.h"
#include "kinesphere/summary_svg.h"

namespace kinesphere {

enum class OutputFormat { kTable, kJson, kCsv };
std::optional<OutputFormat> ParseOutputFormat(const std::string& name);

struct ListOptions {
  std::string db_path = "kinesphere.db";
  OutputFormat format = OutputFormat::kTable;
};

struct SummaryOptions {
  std::string db_path = "kinesphere.db";
  // An id, a path, or a unique file-name / path suffix.
  std::string performance;
  bool all = false;  // every raw extremum, not only the selected key-frames
  OutputFormat format = OutputFormat::kTable;
  std::string svg_path;  // also write the summary picture here
  // At most this many key-frames (the most prominent) get a figure in the
  // picture; <= 0: all. The table, JSON and CSV list every key-frame.
  int svg_max_keyframes = kDefaultSummaryMaxKeyframes;
};

// Writes the catalog's performances to `out`.
Status RunList(const ListOptions& options, std::ostream& out);
// Writes one performance's key-frame summary to `out`. An unknown or
// ambiguous performance is kNotFound / kInvalidArgument, listing candidates.
Status RunSummary(const SummaryOptions& options, std::ostream& out);

}  // namespace kinesphere

#endif  // KINESPHERE_QUERY_H_
