// Reordering: one grain array (16-byte elements) gathered into the new order.
layout(local_size_x = 256) in;
layout(std430, binding = 24) readonly buffer CopySource { uvec4 source[]; };
layout(std430, binding = 25) writeonly buffer CopyTarget { uvec4 target[]; };
layout(std430, binding = 28) readonly buffer ReorderKeys { uvec2 rKeys[]; };

void main() {
  uint w = gl_GlobalInvocationID.x;
  if (w >= P.grainCount) return;
  target[w] = source[rKeys[w].y];
}
