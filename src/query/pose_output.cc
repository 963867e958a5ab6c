// Presentation of query-by-pose and similar answers: table, JSON, CSV.
#include <nlohmann/json.hpp>
#include <sstream>

#include "kinesphere/pose_search.h"
#include "kinesphere/query.h"
#include "util/text_output.h"

namespace kinesphere {
namespace {

// "filter": what --where/--tag kept, or null; "filter_performance_count":
// how many searchable performances passed it.
void AddFilter(nlohmann::json* query, const std::string& filter, int kept) {
  (*query)["filter"] =
      filter.empty() ? nlohmann::json(nullptr) : nlohmann::json(filter);
  if (!filter.empty()) (*query)["filter_performance_count"] = kept;
}

using internal::CsvField;
using internal::Fixed;
using internal::PrintJson;
using internal::PrintTable;
using nlohmann::json;

// A result's path for people, with how many copies of the same recording
// it stands for.
std::string ShownPath(const std::string& path,
                      const std::vector<std::string>& same_recording) {
  if (same_recording.empty()) return path;
  return path + " (+" + std::to_string(same_recording.size()) +
         (same_recording.size() == 1 ? " identical copy)"
                                     : " identical copies)");
}

json PoseJson(const PoseAnswer& a, const PoseQueryOptions& o) {
  json results = json::array();
  for (const PoseMatch& m : a.results)
    results.push_back(
        {{"performance", {{"id", m.performance_id}, {"path", m.path}}},
         {"keyframe",
          {{"id", m.keyframe_id}, {"frame", m.frame}, {"time_s", m.time_s}}},
         {"distance", m.distance},
         {"mirrored", m.mirrored},
         {"far", m.far},
         {"match_count", m.matches},
         {"same_recording", m.same_recording}});
  json query = {{"pose", a.query},
                {"form", std::string(PoseFormName(a.form))},
                {"descriptor_version", a.descriptor_version},
                {"n", o.n},
                {"exclude_self", o.exclude_self},
                {"mirror", o.mirror},
                {"all_extrema", o.all_extrema},
                {"exact", a.exact},
                {"match_radius", a.match_radius},
                {"far_beyond", a.far_beyond},
                {"searched_keyframe_count", a.searched},
                {"self_performances", a.self},
                {"notes", a.notes}};
  AddFilter(&query, a.filter, a.filter_performances);
  return json{{"query", query}, {"results", results}};
}

json SimilarJson(const SimilarAnswer& a, const SimilarOptions& o) {
  json results = json::array();
  for (const SimilarMatch& m : a.results) {
    json matched = json::array();
    for (const MatchedKeyframe& k : m.matched)
      matched.push_back({{"query_frame", k.query_frame},
                         {"keyframe_id", k.keyframe_id},
                         {"frame", k.frame},
                         {"distance", k.distance}});
    results.push_back(
        {{"performance", {{"id", m.performance_id}, {"path", m.path}}},
         {"score", m.score},
         {"vote_count", m.votes},
         {"far", m.far},
         {"matched_keyframes", matched},
         {"same_recording", m.same_recording}});
  }
  json query = {{"keyframe_count", a.query_keyframes},
                {"form", std::string(PoseFormName(a.form))},
                {"descriptor_version", a.descriptor_version},
                {"n", o.n},
                {"far_beyond", a.far_beyond},
                {"self_performances", a.self},
                {"notes", a.notes}};
  AddFilter(&query, a.filter, a.filter_performances);
  if (o.file.empty())
    query["performance"] = {{"id", a.query_id}, {"path", a.query_path}};
  else
    query["file"] = o.file;
  return json{{"query", query}, {"results", results}};
}

std::string Dump(const json& j) {
  std::ostringstream out;
  PrintJson(out, j);
  return out.str();
}

void PrintNotes(std::ostream& out, const std::vector<std::string>& notes) {
  for (const std::string& n : notes) out << "note: " << n << '\n';
}

const char* FormText(PoseForm form) {
  switch (form) {
    case PoseForm::kContext:
      return "the pose with 0.7 s before and after it (context form)";
    case PoseForm::kSingle:
      return "the pose alone (single-pose form: the query has no time around "
             "it)";
    case PoseForm::kV1:
      break;
  }
  return "joint positions (version-1 descriptors)";
}

}  // namespace

std::string PoseAnswerJson(const PoseAnswer& a, const PoseQueryOptions& o) {
  return Dump(PoseJson(a, o));
}

std::string SimilarAnswerJson(const SimilarAnswer& a, const SimilarOptions& o) {
  return Dump(SimilarJson(a, o));
}

Status RunPose(const PoseQueryOptions& o, OutputFormat format,
               std::ostream& out) {
  Result<PoseAnswer> a = FindPose(o);
  if (!a.ok()) return a.status();
  switch (format) {
    case OutputFormat::kJson:
      PrintJson(out, PoseJson(*a, o));
      break;
    case OutputFormat::kCsv:
      out << "rank,performance_id,path,keyframe_id,frame,time_s,distance,"
             "mirrored,far,match_count\n";
      for (std::size_t i = 0; i < a->results.size(); ++i) {
        const PoseMatch& m = a->results[i];
        out << i + 1 << ',' << m.performance_id << ',' << CsvField(m.path)
            << ',' << m.keyframe_id << ',' << m.frame << ','
            << Fixed(m.time_s, 4) << ',' << Fixed(m.distance, 5) << ','
            << (m.mirrored ? 1 : 0) << ',' << (m.far ? 1 : 0) << ','
            << m.matches << '\n';
      }
      break;
    case OutputFormat::kTable: {
      PrintNotes(out, a->notes);
      out << "poses like " << a->query
          << (o.mirror ? " (or its mirror image)" : "") << "\ncompared by "
          << FormText(a->form) << ", over " << a->searched << " key-frames"
          << (a->exact ? " (exact scan)" : "");
      if (!a->filter.empty())
        out << ", keeping the " << a->filter_performances
            << " performances that match " << a->filter;
      out << ":\n\n";
      std::vector<std::vector<std::string>> rows;
      bool any_far = false;
      for (std::size_t i = 0; i < a->results.size(); ++i) {
        const PoseMatch& m = a->results[i];
        any_far |= m.far;
        rows.push_back({std::to_string(i + 1), std::to_string(m.performance_id),
                        ShownPath(m.path, m.same_recording),
                        std::to_string(m.keyframe_id), std::to_string(m.frame),
                        Fixed(m.time_s, 3),
                        Fixed(m.distance, 3) + (m.mirrored ? " (m)" : "") +
                            (m.far ? " far" : ""),
                        std::to_string(m.matches)});
      }
      PrintTable(out,
                 {"rank", "id", "path", "keyframe", "frame", "time_s",
                  "distance", "matches"},
                 rows, {true, true, false, true, true, true, true, true});
      if (!a->results.empty() && a->results.front().far)
        out << "\nnothing close: no pose in the archive is like this one (the "
               "best is farther than the same movement scores across "
               "styles)\n";
      else if (any_far)
        out << "\nfar: farther than the same movement scores across styles\n";
      out << "\ndistance: bone directions compared (0 = the same pose; 1.0 is "
             "about one limb turned by 60 degrees); matches: key-frames within "
          << Fixed(a->match_radius, 3) << "; far: beyond "
          << Fixed(a->far_beyond, 2) << "\n";
      break;
    }
  }
  return Status::Ok();
}

Status RunSimilar(const SimilarOptions& o, OutputFormat format,
                  std::ostream& out) {
  Result<SimilarAnswer> a = FindSimilar(o);
  if (!a.ok()) return a.status();
  switch (format) {
    case OutputFormat::kJson:
      PrintJson(out, SimilarJson(*a, o));
      break;
    case OutputFormat::kCsv:
      out << "rank,performance_id,path,score,votes,far,matched_keyframes\n";
      for (std::size_t i = 0; i < a->results.size(); ++i) {
        const SimilarMatch& m = a->results[i];
        out << i + 1 << ',' << m.performance_id << ',' << CsvField(m.path)
            << ',' << Fixed(m.score, 5) << ',' << m.votes << ','
            << (m.far ? 1 : 0) << ',' << m.matched.size() << '\n';
      }
      break;
    case OutputFormat::kTable: {
      PrintNotes(out, a->notes);
      out << "performances like " << a->query << ", by its "
          << a->query_keyframes << " key poses (" << FormText(a->form) << ")";
      if (!a->filter.empty())
        out << ", among the " << a->filter_performances
            << " performances that match " << a->filter;
      out << ":\n\n";
      std::vector<std::vector<std::string>> rows;
      for (std::size_t i = 0; i < a->results.size(); ++i) {
        const SimilarMatch& m = a->results[i];
        rows.push_back({std::to_string(i + 1), std::to_string(m.performance_id),
                        ShownPath(m.path, m.same_recording),
                        Fixed(m.score, 3) + (m.far ? " far" : ""),
                        std::to_string(m.votes) + "/" +
                            std::to_string(a->query_keyframes)});
      }
      PrintTable(out, {"rank", "id", "path", "score", "votes"}, rows,
                 {true, true, false, true, true});
      out << "\nscore: mean distance between the two takes' key poses, each "
             "to its nearest in the other (lower is more alike); votes: the "
             "query's key poses whose nearest pose in the archive is in that "
             "take\n";
      break;
    }
  }
  return Status::Ok();
}

}  // namespace kinesphere
