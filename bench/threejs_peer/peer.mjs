// The three.js peer of kinesphere-index (bench/ingest_vs_threejs.sh):
//
//   node bench/threejs_peer/peer.mjs FILE.bvh...
//
// In one process, for every file: read it, parse it with three.js's
// BVHLoader (skeleton + animation clip), then forward kinematics of every
// joint (End Sites included) of every frame: each bone's local position and
// quaternion are set from the clip's tracks for that frame, the root's
// updateMatrixWorld(true) composes the world matrices, and every bone's world
// position is read out (and summed into a checksum, so that nothing is
// optimised away). Frames are set directly from the tracks rather than
// through an AnimationMixer, which would only add interpolation work: the
// peer is given its fastest honest path.
//
// Prints one line: files, failed, frames, joint positions, checksum and the
// seconds spent in the loop (the whole-process time, node start included,
// is what the comparison script measures).
import { readFileSync } from 'node:fs';
import { BVHLoader } from 'three/addons/loaders/BVHLoader.js';
import { Vector3 } from 'three';

const files = process.argv.slice(2);
if (files.length === 0) {
  console.error('usage: node peer.mjs FILE.bvh...');
  process.exit(2);
}
const loader = new BVHLoader();
const world = new Vector3();
let failed = 0, frames = 0, positions = 0, checksum = 0;
const start = process.hrtime.bigint();
for (const file of files) {
  let result;
  try {
    result = loader.parse(readFileSync(file, 'latin1'));
  } catch (e) {
    ++failed;
    console.error(`${file}: ${e.message}`);
    continue;
  }
  const bones = result.skeleton.bones;
  const root = bones[0];
  // The clip has a position and a quaternion track per bone that is not an
  // End Site, in the bones' order.
  const tracks = result.clip.tracks;
  const animated = [];
  for (const t of tracks) {
    const dot = t.name.lastIndexOf('.');
    animated.push({ kind: t.name.slice(dot + 1), values: t.values });
  }
  const driven = [];  // [bone, positionValues, quaternionValues]
  let k = 0;
  for (const b of bones) {
    if (b.children.length === 0 && b.name === 'ENDSITE') continue;
    const entry = [b, null, null];
    while (k < animated.length) {
      const a = animated[k];
      if (a.kind === 'position' && entry[1] === null) entry[1] = a.values;
      else if (a.kind === 'quaternion' && entry[2] === null) entry[2] = a.values;
      else break;
      ++k;
    }
    driven.push(entry);
  }
  const n = tracks.length > 0 ? tracks[0].times.length : 0;
  for (let f = 0; f < n; ++f) {
    for (const [b, p, q] of driven) {
      if (p) b.position.fromArray(p, 3 * f);
      if (q) b.quaternion.fromArray(q, 4 * f);
    }
    root.updateMatrixWorld(true);
    for (const b of bones) {
      world.setFromMatrixPosition(b.matrixWorld);
      checksum += world.x + world.y + world.z;
      ++positions;
    }
  }
  frames += n;
}
const seconds = Number(process.hrtime.bigint() - start) / 1e9;
console.log(
    `threejs peer: ${files.length} files, ${failed} failed, ${frames} frames, ` +
    `${positions} joint positions, checksum ${checksum.toExponential(6)}, ` +
    `${seconds.toFixed(2)} s`);
