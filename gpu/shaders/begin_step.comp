// First stages of a step, per grain: removeEscaped (a grain whose centre left
// the domain box is flagged inactive and counted; it drops out of every later
// stage), then, for velocity-verlet only, the half kick by the previous
// forces and the drift.
SP_GRAIN_POS
SP_GRAIN_VEL
SP_GRAIN_ANG_MOM
SP_GRAIN_OMEGA
SP_GRAIN_QUAT
SP_GRAIN_INV_INERTIA
SP_GRAIN_FORCE
SP_GRAIN_TORQUE
SP_GRAIN_INFO
layout(local_size_x = 256) in;

void main() {
  int g = int(gl_GlobalInvocationID.x);
  if (W.failed != 0u || g >= int(P.grainCount) || !grainActive(g)) return;
  vec3 x = gPos[g].xyz;
  if (x.x < P.domainMinX || x.y < P.domainMinY || x.z < P.domainMinZ || x.x > P.domainMaxX || x.y > P.domainMaxY ||
      x.z > P.domainMaxZ) {
    gInfo[g].w = 0;
    atomicAdd(W.removedGrains, 1u);
    atomicAdd(W.removedSpheres, uint(gInfo[g].y));
    return;
  }
  if (P.scheme != SP_VELOCITY_VERLET) return;
  float h = P.halfDt;
  float m = gPos[g].w;
  vec3 v = gVel[g].xyz + gForce[g].xyz * (h / m);
  x = x + v * P.dt;
  vec3 L = gAngMom[g].xyz + gTorque[g].xyz * h;
  vec4 q = gQuat[g];
  vec3 invI = gInvInertia[g].xyz;
  vec3 w = angularVelocityFromMomentum(q, invI, L);
  q = integrateOrientation(q, w, P.dt);
  gVel[g].xyz = v;
  gPos[g].xyz = x;
  gAngMom[g].xyz = L;
  gQuat[g] = q;
  gOmega[g].xyz = angularVelocityFromMomentum(q, invI, L);
}
