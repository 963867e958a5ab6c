-- Kinesphere catalog, schema version 4.
-- What an archive knows of a take that is not in its file (performer,
-- piece, style, tags, ...: include/kinesphere/metadata.h), as read from
-- manifests. One value per performance and key. Not cascaded from
-- performances: Catalog::Put replaces a performance's rows but keeps its id,
-- and its metadata with it (a moved file takes both over); Catalog::Remove
-- deletes it.
CREATE TABLE performance_metadata (
  performance_id INTEGER NOT NULL,
  key            TEXT    NOT NULL,  -- normalised column name (NormalKey)
  value          TEXT    NOT NULL,  -- never empty; tags joined by ';'
  source         TEXT    NOT NULL,  -- the manifest it came from, absolute
  source_line    INTEGER NOT NULL,  -- 1-based line of that manifest
  applied_path   TEXT    NOT NULL,  -- the take's path when it was applied
  PRIMARY KEY (performance_id, key)
) WITHOUT ROWID;
CREATE INDEX performance_metadata_by_source ON performance_metadata (source);
