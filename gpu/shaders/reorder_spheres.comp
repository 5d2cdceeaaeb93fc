// Reordering: each grain's spheres move to their new slots (the grain order),
// as CpuSolver::permuteGrains rebuilds them. gInfo is already in the new
// order and still holds the old first sphere.
SP_GRAIN_INFO
SP_SPHERE_BODY
SP_SPHERE_GRAIN
layout(local_size_x = 256) in;
layout(std430, binding = 24) readonly buffer ScanData { uint newFirst[]; };
layout(std430, binding = 25) readonly buffer OldBody { vec4 oldBody[]; };

void main() {
  uint w = gl_GlobalInvocationID.x;
  if (w >= P.grainCount) return;
  ivec4 info = gInfo[w];
  int first = int(newFirst[w]);
  for (int k = 0; k < info.y; ++k) {
    sBody[first + k] = oldBody[info.x + k];
    sGrain[first + k] = int(w);
  }
  gInfo[w].x = first;
}
