// Continuous fill, at an insertion batch only (not a step stage): the world
// centre and radius of every active sphere whose top reaches uFloor, at the
// grains' current poses (as CpuSolver::insertDue computes them), compacted
// with an atomic cursor into near[1..]; near[0].x counts them, near[0].y is
// the watchdog's failed flag. The host tests candidate centres against them
// (solver/insertion.h): the test's outcome does not depend on their order.
SP_GRAIN_POS
SP_GRAIN_QUAT
SP_GRAIN_INFO
SP_SPHERE_BODY
SP_SPHERE_GRAIN
layout(local_size_x = 256) in;
layout(std430, binding = 25) buffer InsertionNear { uvec4 nearHeader; vec4 near[]; };
uniform float uFloor;

void main() {
  int s = int(gl_GlobalInvocationID.x);
  if (s == 0) nearHeader.y = W.failed;
  if (W.failed != 0u || s >= int(P.sphereCount)) return;
  int g = sGrain[s];
  if (!grainActive(g)) return;
  vec4 body = sBody[s];
  vec3 p = gPos[g].xyz + rotateVector(gQuat[g], body.xyz);
  if (p.z + body.w < uFloor) return;
  uint k = atomicAdd(nearHeader.x, 1u);
  near[k] = vec4(p, body.w);
}
