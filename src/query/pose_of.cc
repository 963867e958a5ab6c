// kinesphere-query pose-of: one key-frame's body points, in the --pose-json
// format.
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/take.h"
#include "kinesphere/query.h"
#include "util/text_output.h"

namespace kinesphere {

using internal::CsvField;
using internal::Fixed;
using internal::PrintTable;
using nlohmann::json;

Status RunPoseOf(const PoseOfOptions& o, std::ostream& out) {
  Result<std::unique_ptr<Catalog>> c = Catalog::Open(o.db_path, false);
  if (!c.ok()) return c.status();
  Catalog& cat = **c;
  Catalog::ReadScope snapshot(cat);
  KINESPHERE_RETURN_IF_ERROR(snapshot.status());
  Result<KeyframeRecord> k = cat.Keyframe(o.keyframe);
  if (!k.ok()) return k.status();
  Result<PerformanceRecord> p = cat.Get(k->performance_id);
  if (!p.ok()) return p.status();
  Result<std::vector<SkeletonPoint>> skel = cat.Skeleton(p->id);
  if (!skel.ok()) return skel.status();
  // An unselected raw extremum's points are not stored: read from the file.
  std::vector<KeyframeRecord> one = {std::move(k).value()};
  if (Status st = FillKeyframePoints(*p, &one); !st.ok())
    return st.WithMessage("key-frame " + std::to_string(o.keyframe) +
                          " is a raw extremum whose body points are not "
                          "stored but read from its file: " +
                          st.message());
  const KeyframeRecord* kf = &one.front();
  if (kf->points.size() != 3 * skel->size())
    return Status::Corrupt(
        cat.path() + ": key-frame " + std::to_string(o.keyframe) + " has " +
        std::to_string(kf->points.size() / 3) +
        " points but its performance has " + std::to_string(skel->size()));
  // The stored points: float metres in the file's axes; a missing point is
  // NaN and is left out (JSON has no NaN).
  struct Joint {
    std::string name;
    double x, y, z;
  };
  std::vector<Joint> joints;
  for (std::size_t i = 0; i < skel->size(); ++i) {
    const double x = kf->points[3 * i], y = kf->points[3 * i + 1],
                 z = kf->points[3 * i + 2];
    if (std::isfinite(x) && std::isfinite(y) && std::isfinite(z))
      joints.push_back({(*skel)[i].name, x, y, z});
  }
  switch (o.format) {
    case OutputFormat::kJson: {
      // One joint a line, in the skeleton's order (a json object would
      // sort them by name and spread each over five lines).
      const auto text = [](const json& v) {
        return v.dump(-1, ' ', false, json::error_handler_t::replace);
      };
      out << "{\n  \"unit\": \"m\",\n  \"up\": " << text(p->up)
          << ",\n  \"joints\": {";
      for (std::size_t i = 0; i < joints.size(); ++i) {
        const Joint& q = joints[i];
        out << (i ? ",\n    " : "\n    ") << text(q.name) << ": [" << text(q.x)
            << ", " << text(q.y) << ", " << text(q.z) << "]";
      }
      out << (joints.empty() ? "}\n}\n" : "\n  }\n}\n");
      break;
    }
    case OutputFormat::kCsv:
      out << "name,x_m,y_m,z_m\n";
      for (const Joint& p : joints)
        out << CsvField(p.name) << ',' << Fixed(p.x, 6) << ',' << Fixed(p.y, 6)
            << ',' << Fixed(p.z, 6) << '\n';
      break;
    case OutputFormat::kTable: {
      out << "key-frame " << kf->id << ": frame " << kf->frame << " ("
          << Fixed(kf->time_s, 3) << " s) of performance " << p->id << " "
          << p->path << "; metres, up " << p->up << '\n';
      std::vector<std::vector<std::string>> rows;
      for (const Joint& p : joints)
        rows.push_back({p.name, Fixed(p.x, 4), Fixed(p.y, 4), Fixed(p.z, 4)});
      PrintTable(out, {"point", "x", "y", "z"}, rows,
                 {false, true, true, true});
      break;
    }
  }
  return Status::Ok();
}

}  // namespace kinesphere
