-- Kinesphere catalog, schema version 3.
-- The version of the pose descriptor (include/kinesphere/descriptor.h) that
-- each performance's key-frames were described with. Catalogs made before
-- this column hold version 1; kinesphere-index re-indexes such takes, and a
-- query never mixes two versions in one index.
ALTER TABLE performances ADD COLUMN descriptor_version INTEGER NOT NULL DEFAULT 1;
