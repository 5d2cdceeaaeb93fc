// Reordering (every 200 steps, as the CPU backend): the sort key of each
// grain, its centre's cell (iz << 20) ^ (iy << 10) ^ ix, with the grain index
// as tie-break (a stable sort). Removed grains and the padding up to a power
// of two sort last. After a watchdog trip the order is left as it is.
SP_GRAIN_POS
SP_GRAIN_INFO
layout(local_size_x = 256) in;
layout(std430, binding = 28) buffer ReorderKeys { uvec2 rKeys[]; };
uniform uint uPadded;

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= uPadded) return;
  uint key = SP_NONE;
  if (W.failed != 0u) {
    key = i;
  } else if (i < P.grainCount && grainActive(int(i))) {
    vec3 x = gPos[i].xyz;
    int ix = cellCoord(x.x, P.originX), iy = cellCoord(x.y, P.originY), iz = cellCoord(x.z, P.originZ);
    key = (uint(iz) << 20) ^ (uint(iy) << 10) ^ uint(ix);
  }
  rKeys[i] = uvec2(key, i);
}
