-- Kinesphere catalog, schema version 5: compact storage (issue 13).
-- The encodings are src/store/blob_codec.h's; the kinesphere_pack_* SQL
-- functions that convert older rows are the catalog's own (registered on
-- every writable connection), so this file only runs inside Catalog::Open.
--
-- 1. The volume curve: one row per take instead of one per frame. curve is
--    float32 little-endian volume_l, area_m2, height_m per frame (12 bytes
--    a frame; NaN where the frame has no volume).
CREATE TABLE curves (
  performance_id INTEGER PRIMARY KEY REFERENCES performances(id) ON DELETE CASCADE,
  curve          BLOB    NOT NULL
);
INSERT INTO curves (performance_id, curve)
  SELECT performance_id, kinesphere_pack_curve(frame, volume_l, area_m2, height_m)
  FROM volume_curve GROUP BY performance_id;
DROP TABLE volume_curve;

-- 2. Key-frame body points: kept (int16 about a float32 centre, with a
--    float32 step) for the selected key-frames only. An unselected raw
--    extremum stores an empty blob: its points are read again from the
--    take's file when a picture or pose-of needs them (the content hash must
--    still match), as compare reads the takes it compares.
-- 3. Pose descriptors: int16 with a float32 scale (every raw extremum keeps
--    its descriptor, so pose --all-extrema searches them all).
UPDATE keyframes SET
  points = CASE WHEN selected THEN kinesphere_pack_points(points) ELSE x'' END,
  descriptor = kinesphere_pack_descriptor(descriptor);
-- The file keeps the freed pages until it is vacuumed; kinesphere-index
-- vacuums after this migration (Catalog::Open), new rows reuse them anyway.
