// The take options per file of a run (src/ingest/take_settings.h).
#include "ingest/take_settings.h"

#include <filesystem>

#include "util/text_util.h"

namespace kinesphere::internal {
namespace fs = std::filesystem;

TakeSettings TakeSettings::Make(
    const TakeOptions& run, const std::vector<std::string>& files,
    const std::vector<std::map<std::string, MetadataEntry>>& values) {
  TakeSettings s(run);
  for (std::size_t i = 0; i < files.size() && i < values.size(); ++i) {
    auto it = values[i].find(kMarkersColumn);
    if (it == values[i].end()) continue;
    const MetadataEntry& e = it->second;
    const fs::path given(e.value);
    const std::string path =
        (given.is_absolute() ? given : fs::path(e.source).parent_path() / given)
            .lexically_normal()
            .string();
    auto known = s.by_map_.find(path);
    if (known == s.by_map_.end()) {
      TakeOptions o = run;
      if (Status st = LoadMarkerMap(path, &o); !st.ok()) {
        o = run;
        o.markers_setting = path + "#unreadable";
        o.markers_warning =
            EscapeControl(e.source) + ":" + std::to_string(e.source_line) +
            ": markers: " + EscapeControl(st.message()) +
            (run.markers ? "; indexed with --markers "
                         : "; indexed with the built-in marker rules") +
            " until it reads";
      }
      known = s.by_map_.emplace(path, std::move(o)).first;
    }
    s.by_file_[files[i]] = path;
  }
  return s;
}

const TakeOptions& TakeSettings::For(const std::string& path) const {
  auto it = by_file_.find(path);
  return it == by_file_.end() ? run_ : by_map_.at(it->second);
}

}  // namespace kinesphere::internal
