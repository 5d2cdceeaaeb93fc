// Instantiates every formula of solver/shared/contact_law.glsl as C++ in
// float and in double, compiled with -Werror=float-conversion (see
// solver/CMakeLists.txt): a GLSL built-in missing from Law<Real> silently
// resolves to a C function of another type (C's int abs(int) once truncated
// every reduced mass below 1 kg to 0), and this turns that into a build error.
#include "solver/contact_law.h"

template struct sp::Law<float>;
template struct sp::Law<double>;
