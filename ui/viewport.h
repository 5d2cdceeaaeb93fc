#pragma once
// The 3D viewport: a Qt6 QOpenGLWidget that owns the GL context and drives a
// vtkGenericOpenGLRenderWindow inside it (design.md section 2; Debian's VTK
// Qt module is Qt5-only and is not used). Grains are sphere glyphs
// (vtkGlyph3DMapper) scaled by radius; the funnel is a semi-transparent
// surface, the floor an opaque one. Mouse and wheel events go to a
// vtkGenericRenderWindowInteractor with the trackball-camera style: left drag
// rotates, middle (or shift + left) pans, right drag or the wheel zooms, `r`
// resets the view.
#include <QImage>
#include <QOpenGLWidget>
#include <QString>

#include <vtkSmartPointer.h>

class vtkActor;
class vtkGenericOpenGLRenderWindow;
class vtkGenericRenderWindowInteractor;
class vtkGlyph3DMapper;
class vtkLookupTable;
class vtkObject;
class vtkPointGaussianMapper;
class QTimer;
class vtkPolyData;
class vtkRenderer;
class vtkScalarBarActor;
class vtkSphereSource;

namespace sp::io {
struct TriangleMesh;
}

namespace sp::ui {

enum class ColourBy { Layer, Speed, Region };

class Viewport : public QOpenGLWidget {
  Q_OBJECT
 public:
  explicit Viewport(QWidget* parent = nullptr);
  ~Viewport() override;

  /// Funnel (part 0, semi-transparent) and floor (part 1) surfaces.
  void setSceneGeometry(const io::TriangleMesh& mesh);
  /// Replaces the grains (a point set from ui/grain_data.h; shallow-copied).
  void setGrains(vtkPolyData* grains);
  vtkPolyData* grains() const;
  int sphereCount() const;

  void setColourBy(ColourBy by);
  ColourBy colourBy() const { return colourBy_; }

  /// Frames the funnel, the floor under it and the grains; z up.
  void resetCamera();
  /// The renderer (tests and the frame-rate measurement rotate its camera).
  vtkRenderer* renderer() const;
  /// GL_RENDERER / GL_VERSION of the viewport's context (empty before the first paint).
  QString glRenderer() const { return glRenderer_; }

  /// Renders `frames` frames while rotating the camera by 360/frames degrees
  /// each; returns frames per second of the render (GL finished each frame).
  /// `interactive`: with the lighter mapper used while the mouse drags.
  double measureFrameRate(int frames, bool interactive = false);
  /// Above this many spheres, drags and wheel zooms draw the grains as
  /// shaded sphere splats (vtkPointGaussianMapper, two triangles a sphere);
  /// the glyph spheres come back when the mouse is released.
  static constexpr int kInteractiveSplatSpheres = 8000;
  /// Switches to the splats (above kInteractiveSplatSpheres only) or back to the glyphs.
  void setInteractiveMapper(bool on);
  /// While a run is live, large scenes are drawn with the splats too (every
  /// snapshot is a new frame); the glyphs come back when it pauses.
  void setLive(bool live);
  bool splatting() const { return splatting_; }

  /// The funnel actor's opacity and its surface as drawn (tests).
  double funnelOpacity() const;
  vtkPolyData* funnelSurface() const;

 signals:
  void glReady(const QString& renderer);

 protected:
  void initializeGL() override;
  void paintGL() override;
  void resizeGL(int w, int h) override;
  void mousePressEvent(QMouseEvent* e) override;
  void mouseReleaseEvent(QMouseEvent* e) override;
  void mouseMoveEvent(QMouseEvent* e) override;
  void mouseDoubleClickEvent(QMouseEvent* e) override;
  void wheelEvent(QWheelEvent* e) override;
  void keyPressEvent(QKeyEvent* e) override;

 private:
  void onMakeCurrent(vtkObject*, unsigned long, void*);
  void onIsCurrent(vtkObject*, unsigned long, void*);
  void onFrame(vtkObject*, unsigned long, void*);
  void onRenderRequest(vtkObject*, unsigned long, void*);
  void setEventPosition(const QPointF& p, Qt::KeyboardModifiers m, bool repeat);
  void updateColouring();
  void updateGlyphResolution();

  vtkSmartPointer<vtkGenericOpenGLRenderWindow> window_;
  vtkSmartPointer<vtkGenericRenderWindowInteractor> interactor_;
  vtkSmartPointer<vtkRenderer> renderer_;
  vtkSmartPointer<vtkPolyData> grains_, funnelSurface_;
  vtkSmartPointer<vtkSphereSource> sphere_;
  vtkSmartPointer<vtkGlyph3DMapper> glyphs_;
  vtkSmartPointer<vtkPointGaussianMapper> splats_;
  QTimer* wheelTimer_ = nullptr;
  bool splatting_ = false;
  bool dragging_ = false, live_ = false;
  bool userCamera_ = false;  // the user moved the camera: resizes keep it
  vtkSmartPointer<vtkActor> grainActor_, funnelActor_, floorActor_;
  vtkSmartPointer<vtkLookupTable> speedLut_, regionLut_;
  vtkSmartPointer<vtkScalarBarActor> legend_;
  double geometryBounds_[6] = {-0.015, 0.015, -0.015, 0.015, 0, 0.04};
  ColourBy colourBy_ = ColourBy::Layer;
  bool inPaint_ = false;
  bool initialised_ = false;
  QString glRenderer_;
};

}  // namespace sp::ui
