// Stage: everything that acts on each sphere: other grains' spheres from the
// 27 neighbour cells, as 9 rows of 3 cells, each row one contiguous run of
// the sorted arrays (the CPU's order: dz, dy, then the run in bucket order,
// each bucket in sphere-index order), then floor, funnel and gate. Writes only sphere s's
// own slots; the step's contact count and max overlap ratio are gathered per
// work group with shared-memory atomics, then added with one global atomic each.
SP_GRAIN_POS
SP_GRAIN_VEL
SP_GRAIN_OMEGA
SP_GRAIN_INFO
SP_SPHERE_GRAIN
SP_SPHERE_POS
SP_SPHERE_FORCE
SP_SPHERE_TORQUE
SP_SPHERE_RATIO
SP_BUCKET_START
SP_SORTED
SP_SORTED_POS
SP_SORTED_META
layout(local_size_x = 256) in;
uniform int uGateClosed;
shared uint groupContacts;
shared uint groupRatioBits;

vec3 sumF;
vec3 sumT;
float sphereRatio;
uint sphereContactCount;

void wallContact(WallHit hit, PairLaw law, vec3 xi, float ri, vec3 Xi, vec3 Vi, vec3 Wi, float mi) {
  vec3 normal = -hit.normal;  // sphere -> wall
  vec3 c = xi + normal * (ri - 0.5 * hit.overlap);
  vec3 vci = Vi + cross(Wi, c - Xi);
  vec3 F = contactForce(law, dampingFor(law, mi), normal, hit.overlap, -vci);
  sumF += F;
  sumT += cross(c - Xi, F);
  sphereRatio = max(sphereRatio, hit.overlap / ri);
  sphereContactCount += 1u;
}

void main() {
  int s = int(gl_GlobalInvocationID.x);
  uint t = gl_LocalInvocationID.x;
  sphereContactCount = 0u;
  sphereRatio = 0.0;
  if (t == 0u) {
    groupContacts = 0u;
    groupRatioBits = 0u;
  }
  barrier();
  bool work = W.failed == 0u && s < int(P.sphereCount) && grainActive(sGrain[s]);
  if (work) {
    int gi = sGrain[s];
    vec4 pi = sPos[s];
    vec3 xi = pi.xyz;
    float ri = pi.w;
    vec3 Xi = gPos[gi].xyz, Vi = gVel[gi].xyz, Wi = gOmega[gi].xyz;
    float mi = gPos[gi].w;
    PairLaw lawGG = P.laws[0];
    sumF = vec3(0.0);
    sumT = vec3(0.0);
    int pile = 0;
    int cx = cellCoord(xi.x, P.originX), cy = cellCoord(xi.y, P.originY), cz = cellCoord(xi.z, P.originZ);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy) {
        // Cells cx-1..cx+1 of this row are buckets b0..b0+2 (wrapping at the
        // table end): one run of the sorted arrays, scanned in order.
        uint rowKey = cellKey(0, cy + dy, cz + dz);
        uint b0 = hashCell(cx - 1, cy + dy, cz + dz) & P.tableMask;
        uint runs = b0 + 2u <= P.tableMask ? 1u : 2u;
        for (uint run = 0u; run < runs; ++run) {
          uint first = run == 0u ? bucketStart[b0] : bucketStart[0];
          uint last = runs == 1u ? bucketStart[b0 + 3u]
                                 : (run == 0u ? bucketStart[P.tableMask + 1u] : bucketStart[(b0 + 3u) & P.tableMask]);
          for (uint k = first; k < last; ++k) {
            uvec2 meta = sortedMeta[k];
            if (!keyInRun(meta.y, rowKey, cx)) continue;
            int gj = int(meta.x);
            if (gj == gi) continue;
            vec4 pj = sortedPos[k];
            vec3 d = vec3(pj.x - xi.x, pj.y - xi.y, pj.z - xi.z);
            float reach = ri + pj.w;
            float dist2 = dot(d, d);
            if (dist2 >= reach * reach) continue;
            float dist = sqrt(dist2);
            vec3 normal = dist > 0.0 ? d * (1.0 / dist) : vec3(0.0, 0.0, uint(s) < sorted[k] ? 1.0 : -1.0);
            float overlap = reach - dist;
            vec3 c = xi + normal * (ri - 0.5 * overlap);
            vec3 vci = Vi + cross(Wi, c - Xi);
            vec3 vcj = gVel[gj].xyz + cross(gOmega[gj].xyz, c - gPos[gj].xyz);
            float mj = gPos[gj].w;
            float damping = dampingFor(lawGG, mi * mj / (mi + mj));
            vec3 F = contactForce(lawGG, damping, normal, overlap, vcj - vci);
            sumF += F;
            sumT += cross(c - Xi, F);
            pile |= gInfo[gj].z == SP_REGION_PILE ? 1 : 0;
            sphereRatio = max(sphereRatio, overlap / min(ri, pj.w));
            sphereContactCount += 1u;
          }
        }
      }
    WallHit floorHit = floorContact(xi, ri);
    if (floorHit.overlap > 0.0) {
      wallContact(floorHit, P.laws[2], xi, ri, Xi, Vi, Wi, mi);
      pile = 1;
    }
    if (P.funnel.enabled != 0) {
      WallHit funnelHit = funnelContact(P.funnel, xi, ri);
      if (funnelHit.overlap > 0.0) wallContact(funnelHit, P.laws[1], xi, ri, Xi, Vi, Wi, mi);
    }
    if (uGateClosed != 0) {
      WallHit gateHit = gateContact(xi, ri, P.funnel.centreX, P.funnel.centreY, P.gateZ, P.gateR);
      if (gateHit.overlap > 0.0) wallContact(gateHit, P.laws[1], xi, ri, Xi, Vi, Wi, mi);
    }
    sForce[s] = vec4(sumF, 0.0);
    sTorque[s] = vec4(sumT, float(pile));
    sRatio[s] = sphereRatio;
  }
  // Work-group reduction of the step statistics, then one atomic each
  // (integer and non-negative float bits: order-independent).
  if (sphereContactCount > 0u) {
    atomicAdd(groupContacts, sphereContactCount);
    atomicMax(groupRatioBits, floatBitsToUint(sphereRatio));
  }
  barrier();
  if (t == 0u && W.failed == 0u) {
    uint add = groupContacts;
    if (add > 0u) {
      uint before = atomicAdd(W.contactsLo, add);
      if (before + add < before) atomicAdd(W.contactsHi, 1u);
      atomicMax(W.stepMaxBits, groupRatioBits);
    }
  }
}
