-- Kinesphere catalog, schema version 6 (004 and 005 are other migrations).
-- `pose` and `similar` (and kinesphere-serve, for every request) look up the
-- query's own recording: the performances with its content hash. Without
-- an index that scans every performance.
CREATE INDEX performances_by_content_hash ON performances (content_hash);
