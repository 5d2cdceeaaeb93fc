// Reordering: each grain's spheres move to their new slots (the grain order),
// as CpuSolver::permuteGrains rebuilds them. gInfo is already in the new
// order and still holds the old first sphere. The spheres' contact slots
// (persistent contacts, uSlotRows rows; 0 when the law keeps no history)
// move with them from one half of the slot buffer to the other; they are
// keyed by stable uids, so the partners' new numbers need nothing.
SP_GRAIN_INFO
SP_SPHERE_BODY
SP_SPHERE_GRAIN
SP_CONTACT_SLOTS
layout(local_size_x = 256) in;
layout(std430, binding = 24) readonly buffer ScanData { uint newFirst[]; };
layout(std430, binding = 25) readonly buffer OldBody { vec4 oldBody[]; };
uniform uint uSlotRows;
uniform uint uSlotFrom;  // first entry of the half holding the current history
uniform uint uSlotTo;    // first entry of the half that receives it, renumbered

void main() {
  uint w = gl_GlobalInvocationID.x;
  if (w >= P.grainCount) return;
  ivec4 info = gInfo[w];
  int first = int(newFirst[w]);
  for (int k = 0; k < info.y; ++k) {
    sBody[first + k] = oldBody[info.x + k];
    sGrain[first + k] = int(w);
    for (uint r = 0u; r < uSlotRows; ++r)
      slots[contactSlot(uSlotTo, r, first + k)] = slots[contactSlot(uSlotFrom, r, info.x + k)];
  }
  gInfo[w].x = first;
}
