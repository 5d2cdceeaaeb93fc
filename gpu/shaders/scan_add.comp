// Inclusive prefix sum, second pass: adds the scanned totals of the previous
// groups to every entry of groups 1, 2, ...
layout(local_size_x = 256) in;
layout(std430, binding = 24) buffer ScanData { uint data[]; };
layout(std430, binding = 25) buffer ScanSums { uint sums[]; };
uniform uint uCount;

void main() {
  uint i = gl_GlobalInvocationID.x;
  uint group = i / 1024u;
  if (i >= uCount || group == 0u) return;
  data[i] += sums[group - 1u];
}
