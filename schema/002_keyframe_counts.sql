-- Kinesphere catalog, schema version 2.
-- `list` and `summary` count each performance's key-frames and selected
-- key-frames; this index answers both without visiting the key-frame rows
-- and their blobs (`list` of a million key-frames: 0.39 s -> 0.09 s).
CREATE INDEX keyframes_by_selection ON keyframes (performance_id, selected);
