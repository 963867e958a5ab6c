-- Kinesphere catalog, schema version 7 (issue 19: nothing an archivist
-- wrote is lost).
--
-- 1. A take that was indexed and now fails to read keeps its row: its id,
--    its metadata and its place in `list`. Its key-frames and curve are
--    dropped (the catalog never answers from content its file no longer
--    has) until the file reads again and is indexed under the same id.
--    NULL: readable.
ALTER TABLE performances ADD COLUMN unreadable_since TEXT;  -- ISO 8601 UTC
ALTER TABLE performances ADD COLUMN unreadable_reason TEXT;  -- the error

-- 2. The manifests that gave the catalog its metadata, re-read on every
--    run while they exist (include/kinesphere/metadata.h has the rules).
--    `given` orders the --metadata files: 0 for a folder's kinesphere.csv,
--    else larger for a file given more recently (a manifest given later
--    wins where two give a value).
CREATE TABLE manifests (
  path         TEXT    PRIMARY KEY,        -- absolute, links resolved
  content_hash TEXT    NOT NULL,           -- XXH3-64 of its bytes, last read
  given        INTEGER NOT NULL DEFAULT 0,
  read_at      TEXT    NOT NULL            -- ISO 8601 UTC, last read
) WITHOUT ROWID;
INSERT INTO manifests (path, content_hash, given, read_at)
  -- Before this version a --metadata FILE kept winning over the folders'
  -- manifests: such a file (not named kinesphere.csv) keeps that rank.
  SELECT DISTINCT source, '',
         CASE WHEN source LIKE '%/kinesphere.csv' THEN 0 ELSE 1 END,
         strftime('%Y-%m-%dT%H:%M:%SZ', 'now')
  FROM performance_metadata;
