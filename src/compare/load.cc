// ComparePerformances: the two takes resolved in the catalog and read again
// from their files, which must be what was indexed.
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "kinesphere/compare.h"
#include "kinesphere/read.h"
#include "util/content_hash.h"
#include "util/file_io.h"

namespace kinesphere {
namespace {

Status ReadBytes(const std::string& path, std::string* out) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    return Status::NotFound(path +
                            ": the file is gone since it was indexed "
                            "(re-run kinesphere-index, with --prune to drop "
                            "it)");
  return internal::ReadFileBytes(path, out);
}

// The take as it was indexed, read again.
Result<Motion> Reread(const PerformanceRecord& p) {
  std::string bytes;
  KINESPHERE_RETURN_IF_ERROR(ReadBytes(p.path, &bytes));
  ReadOptions read;
  if (p.unit_source == "user") read.unit = ParseUnit(p.unit);
  if (p.up_source == "user") read.up = ParseUpAxis(p.up);
  std::vector<CompanionFile> companions;
  for (const std::string& c : CompanionFiles(p.path, read)) {
    companions.push_back({c, {}});
    KINESPHERE_RETURN_IF_ERROR(ReadBytes(c, &companions.back().bytes));
  }
  const std::string hash = internal::ContentHash(bytes, companions);
  if (hash != p.content_hash)
    return Status::InvalidArgument(
        p.path + ": the file has changed since it was indexed (content hash " +
        hash + ", catalog " + p.content_hash +
        "); re-run kinesphere-index to compare what it holds now");
  Result<Motion> m = ReadMotionFromBuffers(p.path, bytes, companions, read);
  if (!m.ok()) return m.status();
  if (m->frame_count != p.frames)
    return Status::InvalidArgument(
        p.path + ": reads as " + std::to_string(m->frame_count) +
        " frames but was indexed with " + std::to_string(p.frames) +
        " (an indexer of another version?); re-run kinesphere-index --force");
  return m;
}

struct Loaded {
  PerformanceRecord record;
  VolumeCurve curve;
  std::vector<SkeletonPoint> skeleton;
  std::vector<KeyframeRecord> keyframes;
  CompareInput input;
};

Result<Loaded> Load(Catalog& catalog, const std::string& spec) {
  Result<PerformanceRecord> rec = catalog.FindOne(spec);
  if (!rec.ok()) return rec.status();
  Loaded l;
  l.record = std::move(rec).value();
  const PerformanceRecord& p = l.record;
  if (p.descriptor_note)
    return Status::InvalidArgument(
        p.path + ": the take has no pose descriptors (" + *p.descriptor_note +
        "), so its poses cannot be compared");
  if (p.frames < 2)
    return Status::InvalidArgument(p.path + ": the take has " +
                                   std::to_string(p.frames) +
                                   " frame(s); a comparison needs at least 2");
  Result<VolumeCurve> curve = catalog.Curve(p.id);
  if (!curve.ok()) return curve.status();
  l.curve = std::move(curve).value();
  Result<std::vector<SkeletonPoint>> skel = catalog.Skeleton(p.id);
  if (!skel.ok()) return skel.status();
  l.skeleton = std::move(skel).value();
  Result<std::vector<KeyframeRecord>> kfs = catalog.Keyframes(p.id, true);
  if (!kfs.ok()) return kfs.status();
  l.keyframes = std::move(kfs).value();
  Result<Motion> m = Reread(p);
  if (!m.ok()) return m.status();
  l.input.motion = std::move(m).value();
  l.input.name = p.path;
  l.input.volume_l = l.curve.volume_l;
  for (const KeyframeRecord& k : l.keyframes)
    l.input.keyframes.push_back({k.id, k.frame, k.time_s, k.kind, k.volume_l});
  return l;
}

}  // namespace

Result<PerformanceComparison> ComparePerformances(Catalog& catalog,
                                                  const std::string& spec_a,
                                                  const std::string& spec_b,
                                                  const CompareParams& params) {
  KINESPHERE_RETURN_IF_ERROR(catalog.BeginRead());
  Result<Loaded> a = Load(catalog, spec_a);
  Result<Loaded> b = a.ok() ? Load(catalog, spec_b) : a.status();
  KINESPHERE_RETURN_IF_ERROR(catalog.EndRead());
  if (!a.ok()) return a.status();
  if (!b.ok()) return b.status();
  Result<Comparison> c = CompareTakes(a->input, b->input, params);
  if (!c.ok()) return c.status();
  PerformanceComparison out;
  out.a = std::move(a->record);
  out.b = std::move(b->record);
  out.curve_a = std::move(a->curve);
  out.curve_b = std::move(b->curve);
  out.skeleton_a = std::move(a->skeleton);
  out.skeleton_b = std::move(b->skeleton);
  out.keyframes_a = std::move(a->keyframes);
  out.keyframes_b = std::move(b->keyframes);
  out.comparison = std::move(c).value();
  return out;
}

}  // namespace kinesphere
