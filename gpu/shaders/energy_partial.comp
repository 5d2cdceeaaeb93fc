// sample(), first pass: per work group of 128 grains, the energy terms of
// design.md section 3 in double, reduced by a fixed binary tree (the same
// additions in the same order on every run).
SP_GRAIN_POS
SP_GRAIN_VEL
SP_GRAIN_ANG_MOM
SP_GRAIN_OMEGA
SP_GRAIN_INFO
layout(local_size_x = 128) in;
#define SP_TERMS 16
layout(std430, binding = 26) buffer EnergyPartials { double partials[]; };
shared double terms[SP_TERMS][128];

void main() {
  int g = int(gl_GlobalInvocationID.x);
  uint t = gl_LocalInvocationID.x;
  for (int q = 0; q < SP_TERMS; ++q) terms[q][t] = 0.0LF;
  if (g < int(P.grainCount) && grainActive(g)) {
    double m = double(gPos[g].w);
    vec3 x = gPos[g].xyz, v = gVel[g].xyz, w = gOmega[g].xyz, L = gAngMom[g].xyz;
    int region = gInfo[g].z;
    terms[0][t] = -m * (double(P.gravityX) * double(x.x) + double(P.gravityY) * double(x.y) + double(P.gravityZ) * double(x.z));
    double k0 = 0.5LF * m * double(v.x) * double(v.x);
    double k1 = 0.5LF * m * double(v.y) * double(v.y);
    double k2 = 0.5LF * m * double(v.z) * double(v.z);
    terms[1][t] = k0 + k1 + k2;
    if (region == SP_REGION_PILE) {
      terms[2][t] = k0;
      terms[3][t] = k1;
      terms[4][t] = k2;
    }
    if (region == SP_REGION_STREAM) {
      terms[5][t] = k0;
      terms[6][t] = k1;
      terms[7][t] = k2;
    }
    terms[8][t] = 0.5LF * double(w.x) * double(L.x);
    terms[9][t] = 0.5LF * double(w.y) * double(L.y);
    terms[10][t] = 0.5LF * double(w.z) * double(L.z);
    terms[11 + region][t] = 1.0LF;
  }
  barrier();
  for (uint stride = 64u; stride > 0u; stride >>= 1) {
    if (t < stride)
      for (int q = 0; q < SP_TERMS; ++q) terms[q][t] += terms[q][t + stride];
    barrier();
  }
  if (t < uint(SP_TERMS)) partials[gl_WorkGroupID.x * uint(SP_TERMS) + t] = terms[t][0];
}
