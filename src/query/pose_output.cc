// Presentation of query-by-pose and similar answers: table, JSON, CSV.
#include <algorithm>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "kinesphere/catalog.h"
#include "kinesphere/metadata.h"
#include "kinesphere/pose_search.h"
#include "kinesphere/query.h"
#include "query/naming.h"
#include "util/json_writer.h"
#include "util/text_output.h"

namespace kinesphere {
namespace {

// "filter": what --where/--tag kept, or null; "filter_performance_count":
// how many searchable performances passed it (the keys after "far_beyond"
// and "file", before "form").
void AddFilter(internal::JsonWriter& w, const std::string& filter, int kept) {
  if (filter.empty()) {
    w.Key("filter").Null();
    return;
  }
  w.Key("filter").String(filter);
  w.Key("filter_performance_count").Int(kept);
}

using internal::Count;
using internal::CsvField;
using internal::Fixed;
using internal::PrintTable;

// A result's path for people, with how many copies of the same recording
// it stands for.
std::string ShownPath(const std::string& path,
                      const std::vector<std::string>& same_recording) {
  if (same_recording.empty()) return path;
  return path + " (+" + std::to_string(same_recording.size()) +
         (same_recording.size() == 1 ? " identical copy)"
                                     : " identical copies)");
}

// The names of the bones `mask` lacks ("l_elbow-l_wrist").
std::vector<std::string> MissingBones(std::uint32_t mask) {
  std::vector<std::string> out;
  for (int b = 0; b < kBoneCount; ++b)
    if (!(mask >> b & 1u)) out.push_back(BoneName(b));
  return out;
}

using internal::AddMetadata;
using internal::Cells;
using internal::NamingColumnsOf;

// The JSON documents of pose and similar, written directly (they are made
// for every request of kinesphere-serve); keys in ascending order, as
// nlohmann's objects keep them, so the text is what dumping the same
// document with PrintJson gives (tests/text_output_test.cc).
std::string PoseJson(const PoseAnswer& a, const PoseQueryOptions& o) {
  internal::JsonWriter w;
  w.BeginObject();
  w.Key("query").BeginObject();
  w.Key("all_extrema").Bool(o.all_extrema);
  w.Key("centred").Bool(a.centred);
  w.Key("descriptor_version").Int(a.descriptor_version);
  w.Key("exact").Bool(a.exact);
  w.Key("exclude_self").Bool(o.exclude_self);
  w.Key("far_beyond").Double(a.far_beyond);
  AddFilter(w, a.filter, a.filter_performances);
  w.Key("form").String(std::string(PoseFormName(a.form)));
  w.Key("match_radius").Double(a.match_radius);
  w.Key("mirror").Bool(o.mirror);
  if (a.query_bones != kAllBones)
    w.Key("missing_bones").Strings(MissingBones(a.query_bones));
  w.Key("n").Int(o.n);
  w.Key("notes").Strings(a.notes);
  w.Key("pose").String(a.query);
  w.Key("searched_keyframe_count").Int(a.searched);
  w.Key("self_performances").Ints(a.self);
  w.EndObject();
  w.Key("results").BeginArray();
  for (const PoseMatch& m : a.results) {
    w.BeginObject();
    w.Key("distance").Double(m.distance);
    w.Key("far").Bool(m.far);
    w.Key("keyframe").BeginObject();
    w.Key("frame").Int(m.frame);
    w.Key("id").Int(m.keyframe_id);
    w.Key("time_s").Double(m.time_s);
    w.EndObject();
    w.Key("match_count").Int(m.matches);
    w.Key("mirrored").Bool(m.mirrored);
    if (m.bones != kAllBones)
      w.Key("missing_bones").Strings(MissingBones(m.bones));
    w.Key("performance").BeginObject();
    w.Key("id").Int(m.performance_id);
    AddMetadata(w, m.metadata);
    w.Key("path").String(m.path);
    w.EndObject();
    w.Key("same_recording").Strings(m.same_recording);
    w.EndObject();
  }
  w.EndArray();
  w.EndObject();
  return w.Take();
}

std::string SimilarJson(const SimilarAnswer& a, const SimilarOptions& o) {
  internal::JsonWriter w;
  w.BeginObject();
  w.Key("query").BeginObject();
  w.Key("centred").Bool(a.centred);
  w.Key("descriptor_version").Int(a.descriptor_version);
  w.Key("far_beyond").Double(a.far_beyond);
  if (!o.file.empty()) w.Key("file").String(o.file);
  AddFilter(w, a.filter, a.filter_performances);
  w.Key("form").String(std::string(PoseFormName(a.form)));
  w.Key("keyframe_count").Int(a.query_keyframes);
  w.Key("n").Int(o.n);
  w.Key("notes").Strings(a.notes);
  if (o.file.empty()) {
    w.Key("performance").BeginObject();
    w.Key("id").Int(a.query_id);
    AddMetadata(w, a.query_metadata);
    w.Key("path").String(a.query_path);
    w.EndObject();
  }
  w.Key("self_performances").Ints(a.self);
  w.EndObject();
  w.Key("results").BeginArray();
  for (const SimilarMatch& m : a.results) {
    w.BeginObject();
    w.Key("far").Bool(m.far);
    w.Key("matched_keyframes").BeginArray();
    for (const MatchedKeyframe& k : m.matched) {
      w.BeginObject();
      w.Key("distance").Double(k.distance);
      w.Key("frame").Int(k.frame);
      w.Key("keyframe_id").Int(k.keyframe_id);
      if (k.bones != kAllBones)
        w.Key("missing_bones").Strings(MissingBones(k.bones));
      w.Key("query_frame").Int(k.query_frame);
      w.EndObject();
    }
    w.EndArray();
    w.Key("movement_score");
    if (m.movement_score)
      w.Double(*m.movement_score);
    else
      w.Null();
    if (m.partial > 0) w.Key("partial_count").Int(m.partial);
    w.Key("performance").BeginObject();
    w.Key("id").Int(m.performance_id);
    AddMetadata(w, m.metadata);
    w.Key("path").String(m.path);
    w.EndObject();
    w.Key("same_recording").Strings(m.same_recording);
    w.Key("score").Double(m.score);
    w.Key("vote_count").Int(m.votes);
    w.EndObject();
  }
  w.EndArray();
  w.EndObject();
  return w.Take();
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

// A filter that passed no performance: InvalidArgument when that is
// because a --where KEY (or --tag) names a column no take has
// (CheckFilterColumns), else OK (the answer says nothing matched).
// `catalog` is the query's own when it brought one, else `db` is opened.
Status CheckEmptyFilter(Catalog* catalog, const std::string& db,
                        const MetadataFilter& filter) {
  std::unique_ptr<Catalog> opened;
  if (catalog == nullptr) {
    Result<std::unique_ptr<Catalog>> c = Catalog::Open(db, /*create=*/false);
    if (!c.ok()) return Status::Ok();  // the answer stands as it is
    opened = std::move(c).value();
    catalog = opened.get();
  }
  Result<std::map<std::int64_t, Metadata>> all = catalog->AllMetadata();
  if (!all.ok()) return Status::Ok();
  std::vector<std::string> keys;
  for (const auto& [id, m] : *all)
    for (const auto& [key, value] : m) keys.push_back(key);
  return CheckFilterColumns(filter, OrderMetadataKeys(std::move(keys)));
}

}  // namespace

std::string PoseAnswerJson(const PoseAnswer& a, const PoseQueryOptions& o) {
  return PoseJson(a, o);
}

std::string SimilarAnswerJson(const SimilarAnswer& a, const SimilarOptions& o) {
  return SimilarJson(a, o);
}

Status RunPose(const PoseQueryOptions& o, OutputFormat format,
               std::ostream& out) {
  Result<PoseAnswer> a = FindPose(o);
  if (!a.ok()) return a.status();
  if (!o.filter.empty() && a->filter_performances == 0)
    KINESPHERE_RETURN_IF_ERROR(
        CheckEmptyFilter(o.catalog, o.db_path, o.filter));
  switch (format) {
    case OutputFormat::kJson:
      out << PoseJson(*a, o);
      break;
    case OutputFormat::kCsv: {
      const std::vector<std::string> naming = NamingColumnsOf(a->results);
      out << "rank,performance_id,path,";
      for (const std::string& c : naming) out << CsvField(c) << ',';
      out << "keyframe_id,frame,time_s,distance,mirrored,far,match_count\n";
      for (std::size_t i = 0; i < a->results.size(); ++i) {
        const PoseMatch& m = a->results[i];
        out << i + 1 << ',' << m.performance_id << ',' << CsvField(m.path)
            << ',';
        for (const std::string& cell : Cells(m.metadata, naming))
          out << CsvField(cell) << ',';
        out << m.keyframe_id << ',' << m.frame << ',' << Fixed(m.time_s, 4)
            << ',' << Fixed(m.distance, 5) << ',' << (m.mirrored ? 1 : 0) << ','
            << (m.far ? 1 : 0) << ',' << m.matches << '\n';
      }
      break;
    }
    case OutputFormat::kTable: {
      PrintNotes(out, a->notes);
      // A filter that left nothing to search: the note says why.
      if (!a->filter.empty() && a->searched == 0) break;
      out << "poses like " << a->query
          << (o.mirror ? " (or its mirror image)" : "") << "\ncompared by "
          << FormText(a->form) << ", over " << Count(a->searched, "key-frame")
          << (a->exact ? " (exact scan)" : "")
          << (a->centred ? ", centred (each pose minus its take's mean)"
                         : ", uncentred");
      if (a->query_bones != kAllBones)
        out << ",\nover the query's " << BonesIn(a->query_bones) << " of "
            << kBoneCount << " bones (it has no "
            << MissingBonesText(a->query_bones) << ")";
      if (!a->filter.empty())
        out << ", keeping the " << Count(a->filter_performances, "performance")
            << " that match" << (a->filter_performances == 1 ? "es " : " ")
            << a->filter;
      out << ":\n\n";
      const std::vector<std::string> naming = NamingColumnsOf(a->results);
      std::vector<std::vector<std::string>> rows;
      bool any_far = false, any_partial = false;
      for (std::size_t i = 0; i < a->results.size(); ++i) {
        const PoseMatch& m = a->results[i];
        any_far |= m.far;
        const bool partial = m.bones != a->query_bones;
        any_partial |= partial;
        std::vector<std::string> row = {std::to_string(i + 1),
                                        std::to_string(m.performance_id),
                                        ShownPath(m.path, m.same_recording)};
        for (std::string& cell : Cells(m.metadata, naming))
          row.push_back(std::move(cell));
        for (std::string cell :
             {std::to_string(m.keyframe_id), std::to_string(m.frame),
              Fixed(m.time_s, 3),
              Fixed(m.distance, 3) + (m.mirrored ? " (m)" : "") +
                  (partial ? " (p)" : "") + (m.far ? " far" : ""),
              std::to_string(m.matches)})
          row.push_back(std::move(cell));
        rows.push_back(std::move(row));
      }
      std::vector<std::string> header = {"rank", "id", "path"};
      header.insert(header.end(), naming.begin(), naming.end());
      for (const char* h :
           {"keyframe", "frame", "time_s", "distance", "matches"})
        header.push_back(h);
      std::vector<bool> numeric = {true, true, false};
      numeric.insert(numeric.end(), naming.size(), false);
      numeric.insert(numeric.end(), 5, true);
      PrintTable(out, header, rows, numeric);
      if (!a->results.empty() && a->results.front().far)
        out << "\nnothing close: no pose in the archive is like this one (the "
               "best is farther than the same movement scores across "
               "styles)\n";
      else if (any_far)
        out << "\nfar: farther than the same movement scores across styles\n";
      if (any_partial) {
        out << "\n(p): partial, the key-frame lacks bones the query has, "
               "compared over those both have:\n";
        for (const PoseMatch& m : a->results)
          if (m.bones != a->query_bones)
            out << "  keyframe " << m.keyframe_id << ": no "
                << MissingBonesText(m.bones | ~a->query_bones) << "\n";
      }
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
  if (!o.filter.empty() && a->filter_performances == 0)
    KINESPHERE_RETURN_IF_ERROR(
        CheckEmptyFilter(o.catalog, o.db_path, o.filter));
  switch (format) {
    case OutputFormat::kJson:
      out << SimilarJson(*a, o);
      break;
    case OutputFormat::kCsv: {
      const std::vector<std::string> naming = NamingColumnsOf(a->results);
      out << "rank,performance_id,path,";
      for (const std::string& c : naming) out << CsvField(c) << ',';
      out << "score,votes,far,matched_keyframes,movement_score\n";
      for (std::size_t i = 0; i < a->results.size(); ++i) {
        const SimilarMatch& m = a->results[i];
        out << i + 1 << ',' << m.performance_id << ',' << CsvField(m.path)
            << ',';
        for (const std::string& cell : Cells(m.metadata, naming))
          out << CsvField(cell) << ',';
        out << Fixed(m.score, 5) << ',' << m.votes << ',' << (m.far ? 1 : 0)
            << ',' << m.matched.size() << ','
            << (m.movement_score ? Fixed(*m.movement_score, 5) : "") << '\n';
      }
      break;
    }
    case OutputFormat::kTable: {
      PrintNotes(out, a->notes);
      if (!a->filter.empty() && a->results.empty() &&
          a->filter_performances == 0)
        break;  // a filter nothing passes: the note says so
      out << "performances like " << a->query << ", by its "
          << Count(a->query_keyframes, "key pose") << " (" << FormText(a->form)
          << (a->centred ? ", centred" : ", uncentred") << ")";
      if (!a->filter.empty())
        out << ", among the " << Count(a->filter_performances, "performance")
            << " that match" << (a->filter_performances == 1 ? "es " : " ")
            << a->filter;
      out << ":\n\n";
      const std::vector<std::string> naming = NamingColumnsOf(a->results);
      std::vector<std::vector<std::string>> rows;
      for (std::size_t i = 0; i < a->results.size(); ++i) {
        const SimilarMatch& m = a->results[i];
        std::vector<std::string> row = {std::to_string(i + 1),
                                        std::to_string(m.performance_id),
                                        ShownPath(m.path, m.same_recording)};
        for (std::string& cell : Cells(m.metadata, naming))
          row.push_back(std::move(cell));
        for (std::string cell :
             {Fixed(m.score, 3) +
                  (m.partial > 0
                       ? " (" + std::to_string(m.partial) + " partial)"
                       : "") +
                  (m.far ? " far" : ""),
              std::to_string(m.votes) + "/" +
                  std::to_string(a->query_keyframes),
              m.movement_score ? Fixed(*m.movement_score, 3) : "-"})
          row.push_back(std::move(cell));
        rows.push_back(std::move(row));
      }
      std::vector<std::string> header = {"rank", "id", "path"};
      header.insert(header.end(), naming.begin(), naming.end());
      for (const char* h : {"score", "votes", "movement"}) header.push_back(h);
      std::vector<bool> numeric = {true, true, false};
      numeric.insert(numeric.end(), naming.size(), false);
      numeric.insert(numeric.end(), 3, true);
      PrintTable(out, header, rows, numeric);
      if (std::any_of(a->results.begin(), a->results.end(),
                      [](const SimilarMatch& m) { return m.partial > 0; }))
        out << "\npartial: key poses compared over the bones both have "
               "(markers missing on one side)\n";
      out << "\nscore: mean distance between the two takes' key poses, each "
             "to its nearest in the other (lower is more alike); votes: the "
             "query's key poses whose nearest pose in the archive is in that "
             "take; movement: the mean distance of the two takes' 10 fps "
             "poses matched in time, each take inside the other at 1/3 to 2 "
             "times its tempo (the "
          << a->reranked
          << " with one come first, ordered by it; - : not compared)\n";
      break;
    }
  }
  return Status::Ok();
}

}  // namespace kinesphere
