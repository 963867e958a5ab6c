-- Kinesphere catalog, schema version 10 (issue 22: every marker recording).
--
-- 1. A key-frame's pose descriptor may miss a few bones (descriptor.h,
--    version 3): bone_mask has bit b set for each bone b of CanonicalBones()
--    it has; NULL when it has them all (and when it has no descriptor).
--    The partial ones are few and are searched apart from the pose index
--    (an exact scan over the bones both sides have), so they are indexed.
ALTER TABLE keyframes ADD COLUMN bone_mask INTEGER;
CREATE INDEX keyframes_partial ON keyframes(bone_mask)
  WHERE bone_mask IS NOT NULL;

-- 2. The marker map a take was indexed with (--markers MAP or a manifest's
--    `markers` column): '' for the built-in rules, else the map's path and
--    the XXH3-64 of its bytes ("PATH#HASH"), so that editing the map
--    re-indexes the takes it applies to.
ALTER TABLE performances ADD COLUMN markers TEXT NOT NULL DEFAULT '';
