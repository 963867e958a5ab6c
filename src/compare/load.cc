// ComparePerformances: the two takes resolved in the catalog and read again
// from their files, which must be what was indexed.
#include <string>
#include <vector>

#include "kinesphere/compare.h"
#include "kinesphere/take.h"

namespace kinesphere {
namespace {

struct Loaded {
  PerformanceRecord record;
  VolumeCurve curve;
  std::vector<SkeletonPoint> skeleton;
  std::vector<KeyframeRecord> keyframes;
  CompareInput input;
};

// A take without pose descriptors loads for a comparison of volumes (`by`
// not kPose), marked no_pose.
Result<Loaded> Load(Catalog& catalog, const std::string& spec, CompareBy by) {
  Result<PerformanceRecord> rec = catalog.FindOne(spec);
  if (!rec.ok()) return rec.status();
  Loaded l;
  l.record = std::move(rec).value();
  const PerformanceRecord& p = l.record;
  if (p.descriptor_note && by == CompareBy::kPose)
    return Status::InvalidArgument(
        p.path + ": the take has no pose descriptors (" + *p.descriptor_note +
        "), so its poses cannot be compared (--by volume compares its "
        "volume curve)");
  if (p.frames < 2)
    return Status::InvalidArgument(p.path + ": the take has " +
                                   std::to_string(p.frames) +
                                   " frame(s); a comparison needs at least 2");
  Result<Metadata> meta = catalog.MetadataOf(p.id);
  if (!meta.ok()) return meta.status();
  l.record.metadata = std::move(meta).value();
  Result<VolumeCurve> curve = catalog.Curve(p.id);
  if (!curve.ok()) return curve.status();
  l.curve = std::move(curve).value();
  Result<std::vector<SkeletonPoint>> skel = catalog.Skeleton(p.id);
  if (!skel.ok()) return skel.status();
  l.skeleton = std::move(skel).value();
  Result<std::vector<KeyframeRecord>> kfs = catalog.Keyframes(p.id, true);
  if (!kfs.ok()) return kfs.status();
  l.keyframes = std::move(kfs).value();
  Result<Motion> m = RereadTake(p);
  if (!m.ok()) return m.status();
  l.input.motion = std::move(m).value();
  l.input.name = p.path;
  if (p.descriptor_note) l.input.no_pose = *p.descriptor_note;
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
  Result<Loaded> a = Load(catalog, spec_a, params.by);
  Result<Loaded> b = a.ok() ? Load(catalog, spec_b, params.by) : a.status();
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
