#include "kinesphere/take.h"

#include <algorithm>
#include <filesystem>
#include <limits>
#include <optional>

#include "kinesphere/descriptor.h"
#include "kinesphere/glitches.h"
#include "kinesphere/keyframes.h"
#include "kinesphere/movement.h"
#include "kinesphere/pose_track.h"
#include "kinesphere/selection.h"
#include "take/content_hash.h"
#include "util/file_io.h"
#include "util/text_util.h"

namespace kinesphere {
namespace fs = std::filesystem;

Result<TakeFiles> ReadTakeFiles(const std::string& path,
                                const std::vector<std::string>& companions) {
  TakeFiles t;
  KINESPHERE_RETURN_IF_ERROR(internal::ReadFileBytes(path, &t.bytes));
  t.size = static_cast<std::int64_t>(t.bytes.size());
  for (const std::string& c : companions) {
    t.companions.push_back({c, {}});
    KINESPHERE_RETURN_IF_ERROR(
        internal::ReadFileBytes(c, &t.companions.back().bytes));
    t.size += static_cast<std::int64_t>(t.companions.back().bytes.size());
  }
  t.content_hash = internal::ContentHash(t.bytes, t.companions);
  return t;
}

std::vector<float> KeyframePoints(const Motion& m, int frame) {
  const std::size_t P = m.point_count();
  std::vector<float> pts(3 * P);
  const double s = MetresPer(m.unit);
  const double* x = m.frame(frame);
  for (std::size_t p = 0; p < P; ++p)
    for (int a = 0; a < 3; ++a)
      pts[3 * p + a] = m.is_present(frame, p)
                           ? static_cast<float>(x[3 * p + a] * s)
                           : std::numeric_limits<float>::quiet_NaN();
  return pts;
}

Result<Motion> RereadTake(const PerformanceRecord& p) {
  ReadOptions read;
  if (p.unit_source == "user") read.unit = ParseUnit(p.unit);
  if (p.up_source == "user") read.up = ParseUpAxis(p.up);
  const std::vector<std::string> companion_paths = CompanionFiles(p.path, read);
  std::vector<std::string> all = companion_paths;
  all.insert(all.begin(), p.path);
  for (const std::string& path : all) {
    std::error_code ec;
    if (!fs::exists(path, ec))
      return Status::NotFound(internal::EscapeControl(path) +
                              ": the file is gone since it was indexed "
                              "(re-run kinesphere-index, with --prune to "
                              "drop it)");
  }
  Result<TakeFiles> files = ReadTakeFiles(p.path, companion_paths);
  if (!files.ok()) return files.status();
  const std::string& hash = files->content_hash;
  const std::string& bytes = files->bytes;
  const std::vector<CompanionFile>& companions = files->companions;
  if (hash != p.content_hash)
    return Status::InvalidArgument(
        internal::EscapeControl(p.path) +
        ": the file has changed since it was indexed (content hash " + hash +
        ", catalog " + p.content_hash +
        "); re-run kinesphere-index to use what it holds now");
  Result<Motion> m = ReadMotionFromBuffers(p.path, bytes, companions, read);
  if (!m.ok()) return m.status();
  if (m->frame_count != p.frames)
    return Status::InvalidArgument(
        internal::EscapeControl(p.path) + ": reads as " +
        std::to_string(m->frame_count) + " frames but was indexed with " +
        std::to_string(p.frames) +
        " (an indexer of another version?); re-run kinesphere-index --force");
  return m;
}

Status FillKeyframePoints(const PerformanceRecord& p,
                          std::vector<KeyframeRecord>* keyframes) {
  if (std::none_of(keyframes->begin(), keyframes->end(),
                   [](const KeyframeRecord& k) { return k.points.empty(); }))
    return Status::Ok();
  Result<Motion> m = RereadTake(p);
  if (!m.ok()) return m.status();
  for (KeyframeRecord& k : *keyframes)
    if (k.points.empty() && k.frame >= 0 && k.frame < m->frame_count)
      k.points = KeyframePoints(*m, k.frame);
  return Status::Ok();
}

std::string SelectionName(const TakeOptions& options) {
  return options.raw ? "raw v3" : "default v3";
}

IndexedTake BuildTake(const Motion& m, const TakeOptions& options) {
  IndexedTake t;
  PerformanceRecord& p = t.performance;
  p.format = m.format;
  p.frames = m.frame_count;
  p.fps = m.fps;
  p.points = static_cast<int>(m.point_count());
  p.unit = std::string(UnitName(m.unit));
  p.unit_source = std::string(ProvenanceName(m.unit_source));
  p.up = std::string(UpAxisName(m.up));
  p.up_source = std::string(ProvenanceName(m.up_source));
  p.hull = std::string(HullKindName(options.hull));
  p.selection = SelectionName(options);
  p.warnings = m.warnings;
  p.descriptor_version = kDescriptorVersion;
  // Pose descriptors need the skeleton mapped onto the canonical body;
  // without it the take still has its key-frames.
  std::optional<SkeletonMap> map;
  if (Result<SkeletonMap> r = MapSkeleton(m.point_names); !r.ok())
    p.descriptor_note = r.status().message();
  else
    map = std::move(r).value();
  for (std::size_t i = 0; i < m.point_count(); ++i)
    t.skeleton.push_back(
        {m.point_names[i], i < m.parents.size() ? m.parents[i] : -1});
  t.curve = ComputeVolumeCurve(m, options.hull);
  p.frames_with_gaps = t.curve.frames_with_gaps;
  // Glitched frames (glitches.h): the stored curve keeps them; the
  // selection reads it bridged over them and puts no key-frame there; the
  // descriptors read the glitched points interpolated.
  // Volume spikes no point's jump explains (a ghost marker) are left out
  // of the selection the same way.
  const std::vector<Glitch> glitches = FindGlitches(m);
  FrameFlags excluded = GlitchFrames(m, glitches);
  if (!glitches.empty()) p.warnings.push_back(GlitchWarning(m, glitches));
  const std::vector<VolumeSpike> spikes =
      FindVolumeSpikes(t.curve.volume_l, m.fps, excluded);
  for (const VolumeSpike& sp : spikes)
    for (int f = sp.first_frame; f < sp.first_frame + sp.frames; ++f)
      excluded[f] = 1;
  if (!spikes.empty()) p.warnings.push_back(VolumeSpikeWarning(spikes));
  const std::vector<double> volume =
      glitches.empty() && spikes.empty()
          ? t.curve.volume_l
          : BridgeFrames(t.curve.volume_l, excluded);
  std::vector<Extremum> extrema = FindExtrema(volume);
  extrema.erase(
      std::remove_if(extrema.begin(), extrema.end(),
                     [&](const Extremum& e) { return excluded[e.frame] != 0; }),
      extrema.end());
  SelectionOptions sel = options.selection;
  sel.raw = options.raw;
  const FrameFlags moving = MovingFrames(m, {}, excluded);
  SelectKeyframes(volume, m.fps, sel, &extrema, moving, excluded);
  std::optional<Motion> repaired;
  if (!glitches.empty()) repaired = WithoutGlitches(m, glitches);
  const Motion& described = repaired ? *repaired : m;
  std::vector<int> selected;
  for (const Extremum& e : extrema)
    if (e.selected) selected.push_back(e.frame);
  const Coverage coverage = KeyframeCoverage(moving, m.fps, selected);
  p.moving_s = coverage.moving_s;
  p.covered_s = coverage.covered_s;
  for (const Extremum& e : extrema) {
    KeyframeRecord k;
    k.frame = e.frame;
    k.time_s = e.frame / m.fps;
    k.kind = e.kind;
    k.volume_l = e.value;
    k.area_m2 = t.curve.area_m2[e.frame];
    k.height_m = t.curve.height_m[e.frame];
    k.prominence_l = e.prominence;
    k.selected = e.selected;
    k.points = KeyframePoints(m, e.frame);
    if (map) {
      Result<std::vector<float>> d = FrameDescriptor(described, *map, e.frame);
      if (d.ok()) k.descriptor = std::move(d).value();
    }
    t.keyframes.push_back(std::move(k));
  }
  if (map)
    t.track = MakePoseTrack(m, *map);
  else
    t.track.step = RowStep(m.fps);
  // No 10 fps row has a descriptor (markers missing at every one) but some
  // key-frames do: their mean stands for the take's, so that every take
  // with descriptors is centred.
  if (t.track.mean.empty()) {
    std::vector<float> rows;
    for (const KeyframeRecord& k : t.keyframes)
      if (k.descriptor.size() == static_cast<std::size_t>(kDescriptorDim))
        rows.insert(rows.end(), k.descriptor.begin(), k.descriptor.end());
    t.track.mean = RowsMean(rows.data(), rows.size() / kDescriptorDim);
  }
  // Every key-frame lacked a canonical joint (markers missing there).
  if (map && !t.keyframes.empty() &&
      std::none_of(
          t.keyframes.begin(), t.keyframes.end(),
          [](const KeyframeRecord& k) { return !k.descriptor.empty(); }))
    p.descriptor_note =
        "no key-frame has every canonical joint present (markers missing)";
  return t;
}

}  // namespace kinesphere
