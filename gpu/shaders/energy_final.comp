// sample(), second pass: invocation q sums term q of every group's partials,
// group by group in index order (fixed order, deterministic).
layout(local_size_x = 32) in;
#define SP_TERMS 17
layout(std430, binding = 26) buffer EnergyPartials { double partials[]; };
layout(std430, binding = 27) buffer EnergyResult { double result[]; };
uniform uint uGroups;

void main() {
  uint q = gl_LocalInvocationID.x;
  if (q >= uint(SP_TERMS)) return;
  double sum = 0.0LF;
  for (uint group = 0u; group < uGroups; ++group) sum += partials[group * uint(SP_TERMS) + q];
  result[q] = sum;
}
