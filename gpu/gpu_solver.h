#pragma once
// The GPU backend: the CPU reference's stages (solver/cpu/) as
// OpenGL 4.3 compute kernels over shader storage buffers. The step loop stays
// on the GPU; sample() reduces the energies there and reads back a few
// numbers; snapshot() downloads the buffers. See docs/gpu.md.
#include <memory>
#include <string>
#include <vector>

#include "gpu/gl_context.h"
#include "gpu/shader_program.h"
#include "solver/backend.h"

namespace sp {

/// A float GPU backend in a headless EGL context of its own. Returns null and
/// sets `error` when no OpenGL 4.3 compute context can be made or a kernel
/// does not build (no silent fallback).
std::unique_ptr<Backend> makeGpuBackend(const Scene& scene, const std::vector<GrainInit>& grains, const ResolvedModel& model,
                                        std::string& error);

namespace gpu {

/// The same on a given context (e.g. one wrapping the Qt app's). The context
/// must be current whenever the backend is called.
std::unique_ptr<Backend> makeGpuBackend(std::shared_ptr<GlContext> context, const Scene& scene,
                                        const std::vector<GrainInit>& grains, const ResolvedModel& model, std::string& error);

/// Builds a compute kernel the way the backend does: #version 430, the real /
/// SP_FN defines, gpu/shaders/prelude.glsl, solver/shared/contact_law.glsl,
/// gpu/shaders/common.glsl, then `body` under the name `kernelName`. Errors
/// name the kernel and map lines back to the part they are in. `defines`
/// (whole "#define ..." lines) go into the preamble.
bool buildKernel(const std::string& kernelName, const std::string& body, ShaderProgram& program, std::string& error,
                 const std::string& defines = "");

}  // namespace gpu
}  // namespace sp
