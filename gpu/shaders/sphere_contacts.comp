// Stage: everything that acts on each sphere: other grains' spheres from the
// 27 neighbour cells, as 9 rows of 3 cells, each row one contiguous run of
// the sorted arrays (the CPU's order: dz, dy, then the run in bucket order,
// each bucket in sphere-index order), then floor, funnel and gate. Writes only sphere s's
// own slots; the step's contact count and max overlap ratio are gathered per
// work group with shared-memory atomics, then added with one global atomic each.
//
// Two ways to evaluate a grain-grain contact (SP_CONTACT_PATH, defined by the
// host when it compiles this kernel for a scene):
//  0  history-free laws (regularised Coulomb, frictionless, no rolling): each
//     sphere evaluates the pair from its own side with contactForce (the
//     original path, unchanged);
//  1, 2  springs or rolling couples: both spheres evaluate the pair in the
//     CPU's pairForces orientation (i = the lower sphere index), the same
//     inputs and the same expression on both threads, so the two results are
//     bit-identical and exactly opposite; with 2 the history is kept in the
//     contact slots (common.glsl), as seen from the lower stable uid, read
//     from the previous step's half and written to the other half.
SP_GRAIN_POS
SP_GRAIN_VEL
SP_GRAIN_OMEGA
SP_GRAIN_INFO
SP_GRAIN_META
SP_SPHERE_GRAIN
SP_SPHERE_POS
SP_SPHERE_FORCE
SP_SPHERE_TORQUE
SP_BUCKET_START
SP_SORTED
SP_SORTED_POS
SP_SORTED_META
SP_CONTACT_SLOTS
layout(local_size_x = 256) in;
uniform int uGateClosed;
#define SP_PATH_PER_SIDE 0
#define SP_PATH_PAIRED 1
#define SP_PATH_PAIRED_WITH_HISTORY 2
#ifndef SP_CONTACT_PATH
#define SP_CONTACT_PATH SP_PATH_PER_SIDE
#endif
uniform int uRolling;      // 1: the law has a rolling couple (added to the torque as the CPU does)
uniform int uRollingRows;  // 1: slots carry B rows (epsd rolling springs)
uniform uint uSlotRead;    // first entry of the half holding the previous step's history
uniform uint uSlotWrite;   // first entry of the half this step writes
shared uint groupContacts;
shared uint groupRatioBits;

vec3 sumF;
vec3 sumT;
float sphereRatio;
uint sphereContactCount;

// ---- contact slots ---------------------------------------------------------------
ContactHistory noHistory() {
  ContactHistory h;
  h.spring = vec3(0.0);
  h.rollingSpring = vec3(0.0);
  return h;
}

// The history of slot `row` of sphere s in the half read this step.
ContactHistory readSlot(uint row, int s, uvec4 a) {
  ContactHistory h;
  h.spring = uintBitsToFloat(a.xyz);
  h.rollingSpring = uRollingRows != 0 ? uintBitsToFloat(slots[contactSlot(uSlotRead, row + SP_SLOT_ROWS, s)].xyz) : vec3(0.0);
  return h;
}

void writeSlot(uint row, int s, uint key, ContactHistory h) {
  slots[contactSlot(uSlotWrite, row, s)] = uvec4(floatBitsToUint(h.spring), key);
  if (uRollingRows != 0) slots[contactSlot(uSlotWrite, row + SP_SLOT_ROWS, s)] = uvec4(floatBitsToUint(h.rollingSpring), 0u);
}

void clearSlot(uint row, int s) { slots[contactSlot(uSlotWrite, row, s)] = uvec4(0u, 0u, 0u, SP_NONE); }

// The grain-grain slot of sphere s keyed by partner uid in the half read, or
// -1. The used slots are 0..count-1 (SP_NONE ends them); the scan starts
// after the last match, because partners come in the same grid order step
// after step, so most lookups take one read.
int findPairSlot(int s, uint uid, inout uint hint) {
  uint k = hint;
  for (uint tries = 0u; tries <= uint(SP_PAIR_SLOTS); ++tries) {
    if (k >= uint(SP_PAIR_SLOTS)) k = 0u;
    uint key = slots[contactSlot(uSlotRead, k, s)].w;
    if (key == uid) {
      hint = k + 1u;
      return int(k);
    }
    k = key == SP_NONE ? 0u : k + 1u;  // past the used slots: go on from the first
    if (k == hint) break;              // all seen
  }
  return -1;
}

// ---- walls -------------------------------------------------------------------------
// One wall contact of sphere s; part is the wall slot (0 floor, 1 funnel, 2 gate).
void wallContact(WallHit hit, PairLaw law, int part, int s, vec3 xi, float ri, vec3 Xi, vec3 Vi, vec3 Wi, float mi) {
  vec3 normal = -hit.normal;  // sphere -> wall
  vec3 c = contactPoint(xi, ri, normal, hit.overlap);
  vec3 vci = pointVelocity(Vi, Wi, Xi, c);
  vec3 F;
  if (SP_CONTACT_PATH == SP_PATH_PER_SIDE) {
    F = contactForce(law, dampingFor(law, mi), normal, hit.overlap, -vci);
  } else {
    uint row = uint(SP_PAIR_SLOTS + part);
    ContactHistory h = noHistory();
    if (SP_CONTACT_PATH == SP_PATH_PAIRED_WITH_HISTORY) {
      uvec4 a = slots[contactSlot(uSlotRead, row, s)];
      if (a.w != SP_NONE) h = readSlot(row, s, a);
    }
    ContactResult r = contactWithHistory(law, dampingFor(law, mi), normal, hit.overlap, -vci, Wi, h, P.dt);
    F = r.force;
    sumT += r.couple;
    if (SP_CONTACT_PATH == SP_PATH_PAIRED_WITH_HISTORY) writeSlot(row, s, 0u, r.history);
  }
  sumF += F;
  sumT += cross(c - Xi, F);
  sphereRatio = max(sphereRatio, hit.overlap / ri);
  sphereContactCount += 1u;
}

// A wall part the sphere does not touch this step: its contact forgets.
void wallOpen(int part, int s) {
  if (SP_CONTACT_PATH == SP_PATH_PAIRED_WITH_HISTORY) clearSlot(uint(SP_PAIR_SLOTS + part), s);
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
    uint ownUid = SP_CONTACT_PATH == SP_PATH_PAIRED_WITH_HISTORY ? sphereUid(s, gi) : 0u;
    uint hint = 0u, written = 0u, overflows = 0u;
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
            float overlap = reach - dist;
            float mj = gPos[gj].w;
            if (SP_CONTACT_PATH == SP_PATH_PER_SIDE) {
              vec3 normal = dist > 0.0 ? d * (1.0 / dist) : vec3(0.0, 0.0, uint(s) < sorted[k].x ? 1.0 : -1.0);
              vec3 c = contactPoint(xi, ri, normal, overlap);
              vec3 vci = pointVelocity(Vi, Wi, Xi, c);
              vec3 vcj = pointVelocity(gVel[gj].xyz, gOmega[gj].xyz, gPos[gj].xyz, c);
              float damping = dampingFor(lawGG, mi * mj / (mi + mj));
              vec3 F = contactForce(lawGG, damping, normal, overlap, vcj - vci);
              sumF += F;
              sumT += cross(c - Xi, F);
            } else {
              uvec2 other = sorted[k];  // partner's sphere index and uid
              bool ownLower = uint(s) < other.x;
              vec3 normal = dist > 0.0 ? d * (1.0 / dist) : vec3(0.0, 0.0, ownLower ? 1.0 : -1.0);
              // The pair as CpuSolver::pairForces sees it: a = the lower
              // sphere index, b = the higher; normal a -> b.
              int ga = ownLower ? gi : gj, gb = ownLower ? gj : gi;
              vec3 xa = ownLower ? xi : pj.xyz;
              float ra = ownLower ? ri : pj.w;
              vec3 na = ownLower ? normal : -normal;
              vec3 c = contactPoint(xa, ra, na, overlap);
              vec3 Xa = gPos[ga].xyz, Xb = gPos[gb].xyz, Wa = gOmega[ga].xyz, Wb = gOmega[gb].xyz;
              vec3 vca = pointVelocity(gVel[ga].xyz, Wa, Xa, c);
              vec3 vcb = pointVelocity(gVel[gb].xyz, Wb, Xb, c);
              float ma = gPos[ga].w, mb = gPos[gb].w;
              float damping = dampingFor(lawGG, ma * mb / (ma + mb));
              // History is stored as seen from the lower uid, used as seen from a.
              ContactHistory h = noHistory();
              float toA = 1.0;
              if (SP_CONTACT_PATH == SP_PATH_PAIRED_WITH_HISTORY) {
                uint uidA = ownLower ? ownUid : other.y, uidB = ownLower ? other.y : ownUid;
                toA = uidA < uidB ? 1.0 : -1.0;
                int found = findPairSlot(s, other.y, hint);
                if (found >= 0) {
                  uint row = uint(found);
                  h = readSlot(row, s, slots[contactSlot(uSlotRead, row, s)]);
                  h.spring = h.spring * toA;
                  h.rollingSpring = h.rollingSpring * toA;
                }
              }
              ContactResult r = contactWithHistory(lawGG, damping, na, overlap, vcb - vca, Wa - Wb, h, P.dt);
              if (SP_CONTACT_PATH == SP_PATH_PAIRED_WITH_HISTORY) {
                if (written < uint(SP_PAIR_SLOTS)) {
                  r.history.spring = r.history.spring * toA;
                  r.history.rollingSpring = r.history.rollingSpring * toA;
                  writeSlot(written, s, other.y, r.history);
                  ++written;
                } else {
                  ++overflows;  // this contact's history is lost (counted, reported by the host)
                }
              }
              float own = ownLower ? 1.0 : -1.0;
              vec3 F = r.force * own;
              sumF += F;
              sumT += cross(c - Xi, F);
              if (uRolling != 0) sumT += r.couple * own;
            }
            pile |= gInfo[gj].z == SP_REGION_PILE ? 1 : 0;
            sphereRatio = max(sphereRatio, overlap / min(ri, pj.w));
            sphereContactCount += 1u;
          }
        }
      }
    if (SP_CONTACT_PATH == SP_PATH_PAIRED_WITH_HISTORY) {
      if (written < uint(SP_PAIR_SLOTS)) clearSlot(written, s);  // ends this sphere's used slots
      if (overflows > 0u) atomicAdd(W.slotOverflows, overflows);
    }
    WallHit floorHit = floorContact(xi, ri);
    if (floorHit.overlap > 0.0) {
      wallContact(floorHit, P.laws[2], 0, s, xi, ri, Xi, Vi, Wi, mi);
      pile = 1;
    } else {
      wallOpen(0, s);
    }
    bool funnelTouched = false;
    if (P.funnel.enabled != 0) {
      WallHit funnelHit = funnelContact(P.funnel, xi, ri);
      if (funnelHit.overlap > 0.0) {
        wallContact(funnelHit, P.laws[1], 1, s, xi, ri, Xi, Vi, Wi, mi);
        funnelTouched = true;
      }
    }
    if (!funnelTouched) wallOpen(1, s);
    bool gateTouched = false;
    if (uGateClosed != 0) {
      WallHit gateHit = gateContact(xi, ri, P.funnel.centreX, P.funnel.centreY, P.gateZ, P.gateR);
      if (gateHit.overlap > 0.0) {
        wallContact(gateHit, P.laws[1], 2, s, xi, ri, Xi, Vi, Wi, mi);
        gateTouched = true;
      }
    }
    if (!gateTouched) wallOpen(2, s);  // open, or the gate has gone
    sForce[s] = vec4(sumF, sphereRatio);
    sTorque[s] = vec4(sumT, float(pile));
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
