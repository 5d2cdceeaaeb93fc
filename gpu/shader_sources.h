#pragma once
// GLSL text built into the binary at build time (gpu/embed_shaders.cmake):
// solver/shared/contact_law.glsl and gpu/shaders/*, by their source paths.
namespace sp::gpu {

/// The text of an embedded GLSL file, e.g. "gpu/shaders/sphere_contacts.comp"
/// or "solver/shared/contact_law.glsl"; null if there is no such file.
const char* embeddedShader(const char* name);

}  // namespace sp::gpu
