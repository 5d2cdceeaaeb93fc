#pragma once
// The OpenGL format VTK's OpenGL2 backend needs (core profile >= 3.2). It
// must be the default before the QApplication is constructed; the app and
// the GUI tests both call this.
#include <QSurfaceFormat>

namespace sp::ui {

inline void setDefaultSurfaceFormat() {
  QSurfaceFormat f;
  f.setRenderableType(QSurfaceFormat::OpenGL);
  f.setVersion(3, 2);
  f.setProfile(QSurfaceFormat::CoreProfile);
  f.setDepthBufferSize(24);
  f.setStencilBufferSize(8);
  f.setAlphaBufferSize(8);
  f.setSamples(0);
  f.setSwapInterval(0);  // no vsync: the frame-rate measurement counts real frames
  QSurfaceFormat::setDefaultFormat(f);
}

}  // namespace sp::ui
