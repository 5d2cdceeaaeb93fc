// The GL situations: a headless context and what it reports, a kernel that
// does not compile, no context at all.
#include <gtest/gtest.h>

#include <epoxy/egl.h>

#include "gpu_scenes.h"
#include "gpu/shader_program.h"

namespace sp::gputest {
namespace {

TEST(GpuContext, HeadlessContextReportsRendererAndVersion) {
  SP_REQUIRE_EGL_DISPLAY();
  std::string error;
  auto gl = gpu::GlContext::createHeadless(error);
  ASSERT_TRUE(gl) << error;
  std::printf("[ gpu ] %s via %s\n", gl->description().c_str(), gl->platform().c_str());
  EXPECT_FALSE(gl->renderer().empty());
  EXPECT_GE(gl->glVersion(), 43);
  EXPECT_TRUE(gl->ownsContext());
  // The same context seen through the wrapper the app will use.
  auto wrapped = gpu::GlContext::wrapCurrent(error);
  ASSERT_TRUE(wrapped) << error;
  EXPECT_EQ(wrapped->renderer(), gl->renderer());
  EXPECT_FALSE(wrapped->ownsContext());
}

TEST(GpuContext, CompileErrorNamesKernelAndLine) {
  SP_REQUIRE_EGL_DISPLAY();
  std::string error;
  auto gl = gpu::GlContext::createHeadless(error);
  ASSERT_TRUE(gl) << error;
  const std::string body =
      "layout(local_size_x = 1) in;\n"
      "void main() {\n"
      "  float ok = 1.0;\n"
      "  float broken = undefinedThing * ok;\n"
      "}\n";
  gpu::ShaderProgram p;
  EXPECT_FALSE(gpu::buildKernel("broken_kernel.comp", body, p, error));
  std::printf("[ gpu ] %s\n", error.c_str());
  EXPECT_NE(error.find("broken_kernel.comp"), std::string::npos) << error;
  EXPECT_NE(error.find("broken_kernel.comp:4"), std::string::npos) << "line 4 of the kernel, past the shared headers: " << error;
  EXPECT_NE(error.find("undefinedThing"), std::string::npos) << error;
  // A good kernel builds with the same prepended headers.
  EXPECT_TRUE(gpu::buildKernel("fine.comp", "layout(local_size_x = 1) in;\nvoid main() {}\n", p, error)) << error;
}

TEST(GpuContext, LogMappingCoversSharedHeaderAndNvidiaFormat) {
  const std::vector<gpu::ShaderPart> parts = {{"prelude.glsl", ""}, {"solver/shared/contact_law.glsl", ""}, {"k.comp", ""}};
  const std::vector<int> first = {2, 10, 300};
  EXPECT_EQ(gpu::ShaderProgram::mapLog("0:12(3): error: x\n", parts, first), "solver/shared/contact_law.glsl:3(3): error: x\n");
  EXPECT_EQ(gpu::ShaderProgram::mapLog("0(305) : error C1008: y", parts, first), "k.comp:6 : error C1008: y");
}

TEST(GpuContext, NoCurrentContextIsAClearError) {
  SP_REQUIRE_EGL_DISPLAY();
  eglMakeCurrent(eglGetCurrentDisplay(), EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  std::string error;
  auto gl = gpu::GlContext::wrapCurrent(error);
  EXPECT_FALSE(gl);
  EXPECT_NE(error.find("no OpenGL context is current"), std::string::npos) << error;
  Scene s = explicitScene(1.0);
  s.grains = {sphereAt({0, 0, 0.1})};
  const auto grains = buildInitialGrains(s).grains;
  const auto model = resolveModel(s, grains);
  auto backend = gpu::makeGpuBackend(nullptr, s, grains, model, error);
  EXPECT_FALSE(backend);
  EXPECT_NE(error.find("no OpenGL context"), std::string::npos) << error;
}

}  // namespace
}  // namespace sp::gputest
