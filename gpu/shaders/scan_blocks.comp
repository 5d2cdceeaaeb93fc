// Inclusive prefix sum, first pass: each work group scans 1024 consecutive
// entries of `data` in place and writes its total to `sums[group]`.
// Integer sums, so the result does not depend on any scheduling.
layout(local_size_x = 64) in;  // 16 entries each: few barriers
layout(std430, binding = 24) buffer ScanData { uint data[]; };
layout(std430, binding = 25) buffer ScanSums { uint sums[]; };
uniform uint uCount;
shared uint partial[64];

void main() {
  uint t = gl_LocalInvocationID.x;
  uint base = gl_WorkGroupID.x * 1024u + t * 16u;
  uint v[16];
  uint run = 0u;
  for (uint k = 0u; k < 16u; ++k) {
    uint i = base + k;
    run += i < uCount ? data[i] : 0u;
    v[k] = run;
  }
  partial[t] = run;
  barrier();
  for (uint stride = 1u; stride < 64u; stride <<= 1) {
    uint add = t >= stride ? partial[t - stride] : 0u;
    barrier();
    partial[t] += add;
    barrier();
  }
  uint before = t > 0u ? partial[t - 1u] : 0u;
  for (uint k = 0u; k < 16u; ++k) {
    uint i = base + k;
    if (i < uCount) data[i] = v[k] + before;
  }
  if (t == 63u) sums[gl_WorkGroupID.x] = partial[63];
}
