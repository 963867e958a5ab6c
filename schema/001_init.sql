-- Kinesphere catalog, schema version 1.
-- Units: litres, square metres, metres, seconds. Frames are 0-based.

-- One row per indexed motion file.
CREATE TABLE performances (
  id            INTEGER PRIMARY KEY,
  path          TEXT    NOT NULL UNIQUE,  -- absolute, lexically normal
  size          INTEGER NOT NULL,         -- bytes (+ the ASF's, for .amc)
  mtime_ns      INTEGER NOT NULL,         -- modification time, ns (latest of the file and its ASF)
  content_hash  TEXT    NOT NULL,         -- XXH3-64 of the bytes, 16 hex (+ 16 for the ASF)
  format        TEXT    NOT NULL,         -- bvh | c3d | trc | amc
  frames        INTEGER NOT NULL,
  fps           REAL    NOT NULL,
  points        INTEGER NOT NULL,         -- body points per frame
  unit          TEXT    NOT NULL,         -- mm | cm | m | in | cmu
  unit_source   TEXT    NOT NULL,         -- file | inferred | default | user
  up            TEXT    NOT NULL,         -- y | z | x
  up_source     TEXT    NOT NULL,
  hull          TEXT    NOT NULL,         -- prism | 3d
  selection     TEXT    NOT NULL,         -- how key-frames were selected
  frames_with_gaps INTEGER NOT NULL DEFAULT 0,
  warnings      TEXT    NOT NULL DEFAULT '[]',  -- JSON array of strings
  descriptor_note TEXT,                   -- why there are no pose
                                          -- descriptors; NULL if there are
  indexed_at    TEXT    NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now'))
);

-- The body points of a performance, in Motion order, with the skeleton.
CREATE TABLE skeleton_points (
  performance_id INTEGER NOT NULL REFERENCES performances(id) ON DELETE CASCADE,
  idx            INTEGER NOT NULL,  -- 0-based point index
  name           TEXT    NOT NULL,
  parent         INTEGER,           -- idx of the parent point; NULL for roots
                                    -- and marker data
  PRIMARY KEY (performance_id, idx)
) WITHOUT ROWID;

-- The kinesphere volume of every frame. NULLs where a frame has no volume
-- (fewer than 3 points present).
CREATE TABLE volume_curve (
  performance_id INTEGER NOT NULL REFERENCES performances(id) ON DELETE CASCADE,
  frame          INTEGER NOT NULL,
  volume_l       REAL,
  area_m2        REAL,
  height_m       REAL,
  PRIMARY KEY (performance_id, frame)
) WITHOUT ROWID;

-- Every raw extremum of the volume curve; `selected` marks the
-- characteristic ones.
CREATE TABLE keyframes (
  id             INTEGER PRIMARY KEY,
  performance_id INTEGER NOT NULL REFERENCES performances(id) ON DELETE CASCADE,
  frame          INTEGER NOT NULL,
  time_s         REAL    NOT NULL,  -- frame / fps
  kind           TEXT    NOT NULL CHECK (kind IN ('max', 'min')),
  volume_l       REAL    NOT NULL,
  area_m2        REAL    NOT NULL,
  height_m       REAL    NOT NULL,
  prominence_l   REAL    NOT NULL,
  selected       INTEGER NOT NULL DEFAULT 1,
  -- The body points at this frame: little-endian float32 x, y, z per point
  -- (skeleton_points order), metres, the file's axes (see performances.up);
  -- NaN for a missing point.
  points         BLOB    NOT NULL,
  -- The pose descriptor (little-endian float32), NULL when the skeleton does
  -- not map onto the canonical body.
  descriptor     BLOB
);
CREATE INDEX keyframes_by_performance ON keyframes (performance_id, frame);

-- Key/value facts about the catalog. 'generation' grows with every change
-- of performances or key-frames (the pose index checks it); 'catalog_id' is
-- random, given at first open; 'last_performances_id' and
-- 'last_keyframes_id' are the largest ids ever used (ids are never reused).
CREATE TABLE meta (
  key   TEXT PRIMARY KEY,
  value TEXT NOT NULL
) WITHOUT ROWID;
INSERT INTO meta (key, value) VALUES ('generation', '0');
