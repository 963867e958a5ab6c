-- Kinesphere catalog, schema version 8 (issue 22.4: key-frames that cover
-- every movement).
--
-- 1. How much of a take's movement its selected key-frames cover
--    (include/kinesphere/movement.h): the seconds of moving frames, and of
--    those the seconds within 0.75 s of a selected key-frame. NULL for a
--    take indexed before they were measured (the next kinesphere-index run
--    re-indexes it: its selection is an older one).
ALTER TABLE performances ADD COLUMN moving_s REAL;
ALTER TABLE performances ADD COLUMN covered_s REAL;

-- 2. A key-frame may be a 'slope' (keyframes.h: the steepest rise or fall of
--    the volume in a movement without an extremum). SQLite cannot change a
--    CHECK constraint in place: the table is made again, ids and rows as
--    they were. No table refers to keyframes, so dropping it removes
--    nothing else.
CREATE TABLE keyframes_v8 (
  id             INTEGER PRIMARY KEY,
  performance_id INTEGER NOT NULL REFERENCES performances(id) ON DELETE CASCADE,
  frame          INTEGER NOT NULL,
  time_s         REAL    NOT NULL,  -- frame / fps
  kind           TEXT    NOT NULL CHECK (kind IN ('max', 'min', 'slope')),
  volume_l       REAL    NOT NULL,
  area_m2        REAL    NOT NULL,
  height_m       REAL    NOT NULL,
  prominence_l   REAL    NOT NULL,  -- 0 for a slope
  selected       INTEGER NOT NULL DEFAULT 1,
  -- The body points (blob_codec.h; empty for an unselected raw extremum).
  points         BLOB    NOT NULL,
  -- The pose descriptor (blob_codec.h), NULL when there is none.
  descriptor     BLOB
);
INSERT INTO keyframes_v8 (id, performance_id, frame, time_s, kind, volume_l,
                           area_m2, height_m, prominence_l, selected, points,
                           descriptor)
  SELECT id, performance_id, frame, time_s, kind, volume_l, area_m2, height_m,
         prominence_l, selected, points, descriptor
  FROM keyframes;
DROP TABLE keyframes;
ALTER TABLE keyframes_v8 RENAME TO keyframes;
CREATE INDEX keyframes_by_performance ON keyframes (performance_id, frame);
CREATE INDEX keyframes_by_selection ON keyframes (performance_id, selected);
