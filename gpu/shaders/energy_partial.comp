// sample(), first pass: work group k sums the energy terms of design.md
// section 3 (and kinetic_flank, term 14, the pile mass above z = 0, term 15, and the pile
// grains' potential, term 16) over grains [256 k, 256 k + 256) in double, invocation q term q,
// grain by grain in index order: a fixed order, so every run rounds alike
// (and no barriers, which are costly on CPU-emulated GPUs).
SP_GRAIN_POS
SP_GRAIN_VEL
SP_GRAIN_ANG_MOM
SP_GRAIN_OMEGA
SP_GRAIN_INFO
layout(local_size_x = 32) in;
#define SP_TERMS 17
#define SP_GRAINS_PER_GROUP 256
layout(std430, binding = 26) buffer EnergyPartials { double partials[]; };
uniform vec3 uImpactZone;  // centre x, centre y, radius [m] (solver/fill.h, ImpactZone)

// Terms: 0 potential, 1 kinetic, 2-4 pile kinetic x/y/z, 5-7 stream
// kinetic x/y/z, 8-10 rotational x/y/z, 11-13 grains per region, 14
// kinetic_flank, 15 pile mass above z = 0, 16 the pile grains' potential.
double term(int q, int g) {
  int region = gInfo[g].z;
  if (q >= 11 && q <= 13) return region == q - 11 ? 1.0LF : 0.0LF;
  double m = double(gPos[g].w);
  vec3 x = gPos[g].xyz;
  double potential =
      -m * (double(P.gravityX) * double(x.x) + double(P.gravityY) * double(x.y) + double(P.gravityZ) * double(x.z));
  if (q == 0) return potential;
  if (q == 15) return region == SP_REGION_PILE && x.z >= 0.0 ? m : 0.0LF;
  if (q == 16) return region == SP_REGION_PILE ? potential : 0.0LF;
  if (q >= 8 && q <= 10) {
    int a = q - 8;
    return 0.5LF * double(gOmega[g][a]) * double(gAngMom[g][a]);
  }
  vec3 v = gVel[g].xyz;
  double k0 = 0.5LF * m * double(v.x) * double(v.x);
  double k1 = 0.5LF * m * double(v.y) * double(v.y);
  double k2 = 0.5LF * m * double(v.z) * double(v.z);
  if (q == 1) return k0 + k1 + k2;
  if (q == 14)
    return region == SP_REGION_PILE && onTheFlank(x, uImpactZone.x, uImpactZone.y, uImpactZone.z) ? k0 + k1 + k2
                                                                                                       : 0.0LF;
  int wanted = q <= 4 ? SP_REGION_PILE : SP_REGION_STREAM;
  if (region != wanted) return 0.0LF;
  int a = (q - 2) % 3;
  return a == 0 ? k0 : a == 1 ? k1 : k2;
}

void main() {
  int q = int(gl_LocalInvocationID.x);
  int begin = int(gl_WorkGroupID.x) * SP_GRAINS_PER_GROUP;
  int end = min(begin + SP_GRAINS_PER_GROUP, int(P.grainCount));
  double sum = 0.0LF;
  if (q < SP_TERMS)
    for (int g = begin; g < end; ++g)
      if (grainActive(g)) sum += term(q, g);
  if (q < SP_TERMS) partials[gl_WorkGroupID.x * uint(SP_TERMS) + uint(q)] = sum;
}
