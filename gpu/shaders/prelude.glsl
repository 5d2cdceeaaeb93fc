// Prepended to every kernel before solver/shared/contact_law.glsl.
// The GLSL built-ins dot, cross, length and normalize are replaced by the
// exact expressions that solver/vec.h uses in C++ (same operations, same
// order, reciprocal-then-multiply for a vector divided by a scalar), so that
// on a driver that neither fuses multiply-adds nor approximates division
// (Mesa llvmpipe) the kernels round exactly like the CPU float backend.
float sp_dot(vec3 a, vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
float sp_dot(vec4 a, vec4 b) { return a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w; }
vec3 sp_cross(vec3 a, vec3 b) { return vec3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x); }
float sp_length(vec3 a) { return sqrt(sp_dot(a, a)); }
float sp_length(vec4 a) { return sqrt(sp_dot(a, a)); }
vec3 sp_normalize(vec3 a) { return a * (1.0 / sp_length(a)); }
vec4 sp_normalize(vec4 a) { return a * (1.0 / sp_length(a)); }
#define dot sp_dot
#define cross sp_cross
#define length sp_length
#define normalize sp_normalize
