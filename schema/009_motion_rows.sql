-- Kinesphere catalog, schema version 9 (issue 21: search by movement).
--
-- The 10 fps rows of every take (include/kinesphere/pose_track.h) and its
-- take mean m, which centred searches subtract. One row per take indexed by
-- a build of this schema or later; a take without one was indexed before
-- it, and the next kinesphere-index run re-indexes it and says so.
--   step:  frames between two rows (max(1, round(fps / 10)));
--   rows:  the number of 10 fps rows;
--   mean:  the mean of the rows (src/store/track_codec.h: a float32 scale
--          and kDescriptorDim int16), empty when the take has none; first,
--          so that reading every mean stays on the table's leaf pages;
--   track: the rows as a pose track (src/store/track_codec.h).
-- The track shares the mean's row rather than the curve's: the catalog of
-- ../shared/mocap is 106 KB smaller so (fewer part-filled pages).
CREATE TABLE take_motion (
  performance_id INTEGER PRIMARY KEY REFERENCES performances(id) ON DELETE CASCADE,
  step           INTEGER NOT NULL,
  rows           INTEGER NOT NULL,
  mean           BLOB    NOT NULL,
  track          BLOB    NOT NULL
);
