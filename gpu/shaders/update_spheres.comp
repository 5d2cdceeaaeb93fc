// Stage: world positions and levers of the child spheres from grain poses,
// their grid cell and bucket, and the bucket counts (bucketStart[b + 1]).
SP_GRAIN_POS
SP_GRAIN_QUAT
SP_GRAIN_INFO
SP_SPHERE_BODY
SP_SPHERE_GRAIN
SP_SPHERE_POS
SP_SPHERE_LEVER
SP_SPHERE_CELL
SP_BUCKET_START
layout(local_size_x = 256) in;

void main() {
  int s = int(gl_GlobalInvocationID.x);
  if (W.failed != 0u || s >= int(P.sphereCount)) return;
  int g = sGrain[s];
  if (!grainActive(g)) {
    sCell[s] = uvec2(0u, SP_NONE);
    return;
  }
  vec4 body = sBody[s];
  vec3 lever = rotateVector(gQuat[g], body.xyz);
  vec3 p = gPos[g].xyz + lever;
  sLever[s] = vec4(lever, 0.0);
  sPos[s] = vec4(p, body.w);
  int ix = cellCoord(p.x, P.originX), iy = cellCoord(p.y, P.originY), iz = cellCoord(p.z, P.originZ);
  uint bucket = hashCell(ix, iy, iz) & P.tableMask;
  sCell[s] = uvec2(cellKey(ix, iy, iz), bucket);
  atomicAdd(bucketStart[bucket + 1u], 1u);
}
