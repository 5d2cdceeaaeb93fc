// Reordering: sphere counts in the new grain order, shifted by one, so that
// the inclusive prefix sum gives each grain's first sphere.
SP_GRAIN_INFO
layout(local_size_x = 256) in;
layout(std430, binding = 24) buffer ScanData { uint data[]; };
layout(std430, binding = 28) buffer ReorderKeys { uvec2 rKeys[]; };

void main() {
  uint w = gl_GlobalInvocationID.x;
  if (w >= P.grainCount) return;
  data[w + 1u] = uint(gInfo[rKeys[w].y].y);
  if (w == 0u) data[0] = 0u;
}
