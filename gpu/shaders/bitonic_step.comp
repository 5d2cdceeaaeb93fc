// One compare-exchange pass of a bitonic sort of (key, index) pairs, ascending
// (block size uK, distance uJ). Deterministic: a fixed network.
layout(local_size_x = 256) in;
layout(std430, binding = 28) buffer ReorderKeys { uvec2 rKeys[]; };
uniform uint uK;
uniform uint uJ;
uniform uint uPadded;

bool pairGreater(uvec2 a, uvec2 b) { return a.x > b.x || (a.x == b.x && a.y > b.y); }

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= uPadded) return;
  uint l = i ^ uJ;
  if (l <= i) return;
  uvec2 a = rKeys[i], b = rKeys[l];
  bool ascending = (i & uK) == 0u;
  if (pairGreater(a, b) == ascending) {
    rKeys[i] = b;
    rKeys[l] = a;
  }
}
