// Presentation of phrase search answers (FindPhrase): table, JSON, CSV.
#include <cmath>
#include <ostream>

#include "kinesphere/phrase_search.h"
#include "kinesphere/query.h"
#include "query/naming.h"
#include "util/json_writer.h"
#include "util/text_output.h"

namespace kinesphere {
namespace {

using internal::AddMetadata;
using internal::Cells;
using internal::Count;
using internal::CsvField;
using internal::Fixed;
using internal::NamingColumnsOf;
using internal::PrintTable;

// Seconds and scores to 4 decimals, as compare's times.
double Round4(double v) { return std::round(v * 1e4) / 1e4; }

void WriteQuery(internal::JsonWriter& w, const PhraseAnswer& a,
                const PhraseOptions& o) {
  w.Key("query").BeginObject();
  w.Key("exact").Bool(a.exact);
  w.Key("exclude_self").Bool(o.exclude_self);
  if (!o.file.empty()) w.Key("file").String(o.file);
  if (a.filter.empty()) {
    w.Key("filter").Null();
  } else {
    w.Key("filter").String(a.filter);
    w.Key("filter_performance_count").Int(a.filter_performances);
  }
  w.Key("from_s").Double(a.from_s);
  w.Key("n").Int(o.n);
  w.Key("notes").Strings(a.notes);
  if (o.file.empty()) {
    w.Key("performance").BeginObject();
    w.Key("id").Int(a.query_id);
    w.Key("path").String(a.query_path);
    w.EndObject();
  }
  w.Key("rows").Int(a.rows);
  w.Key("rows_from_s").Double(Round4(a.rows_from_s));
  w.Key("rows_to_s").Double(Round4(a.rows_to_s));
  w.Key("searched_row_count").Int(a.searched_rows);
  w.Key("searched_take_count").Int(a.searched_takes);
  w.Key("self_performances").Ints(a.self);
  w.Key("to_s").Double(a.to_s);
  w.EndObject();
}

// Keys in ascending order, as the other answers' (pose_output.cc).
std::string PhraseJson(const PhraseAnswer& a, const PhraseOptions& o) {
  internal::JsonWriter w;
  w.BeginObject();
  WriteQuery(w, a, o);
  w.Key("results").BeginArray();
  for (const PhraseMatch& m : a.results) {
    w.BeginObject();
    w.Key("centred_score").Double(Round4(m.centred_score));
    w.Key("from_s").Double(Round4(m.from_s));
    w.Key("performance").BeginObject();
    w.Key("duration_s").Double(Round4(m.frames / m.fps));
    w.Key("fps").Double(m.fps);
    w.Key("frames").Int(m.frames);
    w.Key("id").Int(m.performance_id);
    AddMetadata(w, m.metadata);
    w.Key("path").String(m.path);
    w.EndObject();
    w.Key("raw_score").Double(Round4(m.raw_score));
    w.Key("same_recording").Strings(m.same_recording);
    w.Key("score").Double(Round4(m.score));
    w.Key("seed_count").Int(m.seeds);
    w.Key("tempo_ratio").Double(Round4(m.tempo_ratio));
    w.Key("to_s").Double(Round4(m.to_s));
    w.EndObject();
  }
  w.EndArray();
  w.EndObject();
  return w.Take();
}

std::string ShownPath(const PhraseMatch& m) {
  if (m.same_recording.empty()) return m.path;
  return m.path + " (+" + std::to_string(m.same_recording.size()) +
         (m.same_recording.size() == 1 ? " identical copy)"
                                       : " identical copies)");
}

void WriteTable(const PhraseAnswer& a, std::ostream& out) {
  for (const std::string& n : a.notes) out << "note: " << n << '\n';
  if (!a.filter.empty() && a.filter_performances == 0) return;
  out << "the phrase " << Fixed(a.rows_from_s, 2) << "-"
      << Fixed(a.rows_to_s, 2) << " s of " << a.query << " ("
      << Count(a.rows, "row") << " at 10 fps), searched in "
      << Count(a.searched_takes, "take") << " ("
      << Count(a.searched_rows, "row") << (a.exact ? ", exact scan" : "")
      << ")";
  if (!a.filter.empty())
    out << ", keeping the " << Count(a.filter_performances, "performance")
        << " that match" << (a.filter_performances == 1 ? "es " : " ")
        << a.filter;
  out << ":\n\n";
  const std::vector<std::string> naming = NamingColumnsOf(a.results);
  std::vector<std::vector<std::string>> rows;
  for (std::size_t i = 0; i < a.results.size(); ++i) {
    const PhraseMatch& m = a.results[i];
    std::vector<std::string> row = {
        std::to_string(i + 1), std::to_string(m.performance_id), ShownPath(m)};
    for (std::string& cell : Cells(m.metadata, naming))
      row.push_back(std::move(cell));
    for (std::string cell : {Fixed(m.from_s, 2), Fixed(m.to_s, 2),
                             Fixed(m.score, 3), Fixed(m.tempo_ratio, 2)})
      row.push_back(std::move(cell));
    rows.push_back(std::move(row));
  }
  std::vector<std::string> header = {"rank", "id", "path"};
  header.insert(header.end(), naming.begin(), naming.end());
  for (const char* h : {"from_s", "to_s", "score", "tempo"})
    header.push_back(h);
  std::vector<bool> numeric = {true, true, false};
  numeric.insert(numeric.end(), naming.size(), false);
  numeric.insert(numeric.end(), 4, true);
  PrintTable(out, header, rows, numeric);
  if (a.results.empty()) out << "(no match)\n";
  out << "\nscore: the mean distance of the phrase's poses to those they are "
         "matched with in time, as they are plus each side minus its own "
         "mean posture (0 = the same movement; lower is closer); tempo: "
         "seconds of the match per second of the phrase (1.5 = danced 1.5 "
         "times slower)\n";
}

}  // namespace

std::string PhraseAnswerJson(const PhraseAnswer& a, const PhraseOptions& o) {
  return PhraseJson(a, o);
}

Status RunPhrase(const PhraseOptions& o, OutputFormat format,
                 std::ostream& out) {
  Result<PhraseAnswer> a = FindPhrase(o);
  if (!a.ok()) return a.status();
  switch (format) {
    case OutputFormat::kJson:
      out << PhraseJson(*a, o);
      break;
    case OutputFormat::kCsv: {
      const std::vector<std::string> naming = NamingColumnsOf(a->results);
      out << "rank,performance_id,path,";
      for (const std::string& c : naming) out << CsvField(c) << ',';
      out << "from_s,to_s,score,raw_score,centred_score,tempo_ratio,"
             "seed_count\n";
      for (std::size_t i = 0; i < a->results.size(); ++i) {
        const PhraseMatch& m = a->results[i];
        out << i + 1 << ',' << m.performance_id << ',' << CsvField(m.path)
            << ',';
        for (const std::string& cell : Cells(m.metadata, naming))
          out << CsvField(cell) << ',';
        out << Fixed(m.from_s, 4) << ',' << Fixed(m.to_s, 4) << ','
            << Fixed(m.score, 5) << ',' << Fixed(m.raw_score, 5) << ','
            << Fixed(m.centred_score, 5) << ',' << Fixed(m.tempo_ratio, 4)
            << ',' << m.seeds << '\n';
      }
      break;
    }
    case OutputFormat::kTable:
      WriteTable(*a, out);
      break;
  }
  return Status::Ok();
}

}  // namespace kinesphere
