// The files kinesphere-serve serves as they are, under /static/: its
// scripts (src/serve/static/), compiled in at build time
// (cmake/embed_static.cmake).
#ifndef KINESPHERE_SERVE_STATIC_FILES_H_
#define KINESPHERE_SERVE_STATIC_FILES_H_

#include <string_view>
#include <vector>

namespace kinesphere::internal {

struct StaticFile {
  const char* name;  // "player.js"
  std::string_view text;
};
const std::vector<StaticFile>& StaticFiles();

// The file served at `path` ("/static/player.js"), or nullptr.
inline const StaticFile* FindStaticFile(std::string_view path) {
  constexpr std::string_view kPrefix = "/static/";
  if (path.substr(0, kPrefix.size()) != kPrefix) return nullptr;
  for (const StaticFile& f : StaticFiles())
    if (path.substr(kPrefix.size()) == f.name) return &f;
  return nullptr;
}

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SERVE_STATIC_FILES_H_
