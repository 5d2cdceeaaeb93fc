// Stage: one invocation per bucket sorts its (few) entries by sphere index
// and writes the sorted copies the contact stage reads, with each sphere's
// stable uid beside its index (the key of its persistent contacts).
SP_GRAIN_INFO
SP_GRAIN_META
SP_SPHERE_GRAIN
SP_SPHERE_POS
SP_SPHERE_CELL
SP_BUCKET_START
SP_SORTED
SP_SORTED_POS
SP_SORTED_META
layout(local_size_x = 256) in;

void main() {
  uint b = gl_GlobalInvocationID.x;
  if (W.failed != 0u || b > P.tableMask) return;
  uint begin = bucketStart[b], end = bucketStart[b + 1u];
  for (uint k = begin + 1u; k < end; ++k) {
    uint v = sorted[k].x;
    uint j = k;
    while (j > begin && sorted[j - 1u].x > v) {
      sorted[j].x = sorted[j - 1u].x;
      --j;
    }
    sorted[j].x = v;
  }
  for (uint k = begin; k < end; ++k) {
    uint s = sorted[k].x;
    int g = sGrain[s];
    sorted[k].y = sphereUid(int(s), g);
    sortedPos[k] = sPos[s];
    sortedMeta[k] = uvec2(uint(g), sCell[s].x);
  }
}
