// Stage: counting-sort scatter. The slot inside a bucket comes from an atomic
// cursor, so its order is arbitrary here; sort_buckets restores sphere-index
// order, which makes the result deterministic and equal to the CPU's stable sort.
SP_SPHERE_CELL
SP_BUCKET_START
SP_BUCKET_CURSOR
SP_SORTED
layout(local_size_x = 256) in;

void main() {
  int s = int(gl_GlobalInvocationID.x);
  if (W.failed != 0u || s >= int(P.sphereCount)) return;
  uint bucket = sCell[s].y;
  if (bucket == SP_NONE) return;
  uint slot = bucketStart[bucket] + atomicAdd(bucketCursor[bucket], 1u);
  sorted[slot] = uvec2(uint(s), 0u);  // the uid is filled in by sort_buckets
}
