// sample(), second pass: one work group sums the partials of all groups,
// each invocation a fixed strided subset in a fixed order, then a fixed tree.
layout(local_size_x = 128) in;
#define SP_TERMS 16
layout(std430, binding = 26) buffer EnergyPartials { double partials[]; };
layout(std430, binding = 27) buffer EnergyResult { double result[]; };
uniform uint uGroups;
shared double terms[SP_TERMS][128];

void main() {
  uint t = gl_LocalInvocationID.x;
  for (int q = 0; q < SP_TERMS; ++q) terms[q][t] = 0.0LF;
  for (uint group = t; group < uGroups; group += 128u)
    for (int q = 0; q < SP_TERMS; ++q) terms[q][t] += partials[group * uint(SP_TERMS) + uint(q)];
  barrier();
  for (uint stride = 64u; stride > 0u; stride >>= 1) {
    if (t < stride)
      for (int q = 0; q < SP_TERMS; ++q) terms[q][t] += terms[q][t + stride];
    barrier();
  }
  if (t < uint(SP_TERMS)) result[t] = terms[t][0];
}
