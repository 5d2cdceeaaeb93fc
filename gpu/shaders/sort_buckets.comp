// Stage: one invocation per bucket sorts its (few) entries by sphere index
// and writes the sorted copies the contact stage reads.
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
    uint v = sorted[k];
    uint j = k;
    while (j > begin && sorted[j - 1u] > v) {
      sorted[j] = sorted[j - 1u];
      --j;
    }
    sorted[j] = v;
  }
  for (uint k = begin; k < end; ++k) {
    uint s = sorted[k];
    sortedPos[k] = sPos[s];
    sortedMeta[k] = uvec2(uint(sGrain[s]), sCell[s].x);
  }
}
