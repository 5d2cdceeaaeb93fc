// Stages per grain: reduceToGrains (children's forces and torques plus
// gravity) -> integrate (uMode 1 only) -> updateRegions -> watchdog flags.
// (Removal of escaped grains starts the next step: begin_step.comp.)
// uMode 0 only reduces (the initial forces velocity-verlet needs).
SP_GRAIN_POS
SP_GRAIN_VEL
SP_GRAIN_ANG_MOM
SP_GRAIN_OMEGA
SP_GRAIN_QUAT
SP_GRAIN_INV_INERTIA
SP_GRAIN_FORCE
SP_GRAIN_TORQUE
SP_GRAIN_INFO
SP_SPHERE_FORCE
SP_SPHERE_TORQUE
layout(local_size_x = 256) in;
uniform int uMode;

bool bad(vec3 v) { return any(isnan(v)) || any(isinf(v)); }

void main() {
  int g = int(gl_GlobalInvocationID.x);
  if (W.failed != 0u || g >= int(P.grainCount) || !grainActive(g)) return;
  ivec4 info = gInfo[g];
  float m = gPos[g].w;
  // reduceToGrains
  vec3 f = gravity() * m;
  vec3 t = vec3(0.0);
  int pile = 0;
  for (int s = info.x, e = info.x + info.y; s < e; ++s) {
    f += sForce[s].xyz;
    vec4 ts = sTorque[s];
    t += ts.xyz;
    pile |= ts.w != 0.0 ? 1 : 0;
  }
  gForce[g].xyz = f;
  gTorque[g].xyz = t;
  if (uMode == 0) return;

  // integrate
  vec3 x = gPos[g].xyz, v = gVel[g].xyz, L = gAngMom[g].xyz;
  vec4 q = gQuat[g];
  vec3 invI = gInvInertia[g].xyz;
  vec3 a = f * (1.0 / m);
  float dt = P.dt;
  if (P.scheme == SP_VELOCITY_VERLET) {
    v += a * P.halfDt;
    L += t * P.halfDt;
  } else if (P.scheme == SP_EULER) {
    x += v * dt;
    q = integrateOrientation(q, gOmega[g].xyz, dt);
    v += a * dt;
    L += t * dt;
  } else {
    v += a * dt;
    x += v * dt;
    L += t * dt;
    vec3 w = angularVelocityFromMomentum(q, invI, L);
    q = integrateOrientation(q, w, dt);
  }
  gPos[g].xyz = x;
  gVel[g].xyz = v;
  gAngMom[g].xyz = L;
  gQuat[g] = q;
  gOmega[g].xyz = angularVelocityFromMomentum(q, invI, L);

  // updateRegions: pile is sticky; funnel -> stream below the outlet plane.
  if (info.z != SP_REGION_PILE) {
    if (pile != 0) {
      info.z = SP_REGION_PILE;
    } else if (info.z == SP_REGION_FUNNEL && P.funnelScene != 0 && x.z < P.outletHeight) {
      info.z = SP_REGION_STREAM;
    }
  }

  // watchdog flags; latch.comp turns them into the diagnostic of this step.
  uint kind = bad(x) ? 0u : bad(v) ? 1u : bad(L) ? 2u : 3u;
  if (kind != 3u) atomicMin(W.pendingNan, uint(g) * 4u + kind);
  float stepMax = uintBitsToFloat(W.stepMaxBits);
  if (stepMax > P.maxOverlapRatio)
    for (int s = info.x, e = info.x + info.y; s < e; ++s)
      if (floatBitsToUint(sForce[s].w) == W.stepMaxBits) atomicMin(W.pendingOverlap, uint(s));

  gInfo[g] = info;
}
