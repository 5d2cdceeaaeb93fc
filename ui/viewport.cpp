#include "ui/viewport.h"

#include <QElapsedTimer>
#include <QKeyEvent>
#include <QMouseEvent>
#include <QOpenGLContext>
#include <QOpenGLExtraFunctions>
#include <QTimer>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>
#include <vector>

#include <vtkActor.h>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCommand.h>
#include <vtkDataArray.h>
#include <vtkFloatArray.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkGenericRenderWindowInteractor.h>
#include <vtkGlyph3DMapper.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkLookupTable.h>
#include <vtkOpenGLState.h>
#include <vtkPointData.h>
#include <vtkPointGaussianMapper.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkPolyDataNormals.h>
#include <vtkProperty.h>
#include <vtkProperty2D.h>
#include <vtkRenderer.h>
#include <vtkScalarBarActor.h>
#include <vtkSphereSource.h>
#include <vtkTextProperty.h>

#include "io/funnel_mesh.h"

namespace sp::ui {
namespace {

vtkSmartPointer<vtkPolyData> meshPart(const io::TriangleMesh& mesh, int part) {
  // Only the points this part's triangles use, so that its bounds are its own.
  std::vector<vtkIdType> map(mesh.points.size(), -1);
  auto points = vtkSmartPointer<vtkPoints>::New();
  auto cells = vtkSmartPointer<vtkCellArray>::New();
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (mesh.part[t] != part) continue;
    vtkIdType ids[3];
    for (int k = 0; k < 3; ++k) {
      const size_t p = size_t(mesh.triangles[t][size_t(k)]);
      if (map[p] < 0) map[p] = points->InsertNextPoint(mesh.points[p][0], mesh.points[p][1], mesh.points[p][2]);
      ids[k] = map[p];
    }
    cells->InsertNextCell(3, ids);
  }
  auto pd = vtkSmartPointer<vtkPolyData>::New();
  pd->SetPoints(points);
  pd->SetPolys(cells);
  return pd;
}

}  // namespace

Viewport::Viewport(QWidget* parent) : QOpenGLWidget(parent) {
  setFocusPolicy(Qt::StrongFocus);
  setMinimumSize(200, 200);

  window_ = vtkSmartPointer<vtkGenericOpenGLRenderWindow>::New();
  renderer_ = vtkSmartPointer<vtkRenderer>::New();
  renderer_->SetBackground(0.93, 0.94, 0.96);
  renderer_->SetBackground2(0.62, 0.68, 0.76);
  renderer_->GradientBackgroundOn();
  window_->AddRenderer(renderer_);
  window_->SetMultiSamples(0);

  interactor_ = vtkSmartPointer<vtkGenericRenderWindowInteractor>::New();
  interactor_->SetRenderWindow(window_);
  auto style = vtkSmartPointer<vtkInteractorStyleTrackballCamera>::New();
  interactor_->SetInteractorStyle(style);
  interactor_->EnableRenderOff();  // renders happen in paintGL only

  window_->AddObserver(vtkCommand::WindowMakeCurrentEvent, this, &Viewport::onMakeCurrent);
  window_->AddObserver(vtkCommand::WindowIsCurrentEvent, this, &Viewport::onIsCurrent);
  window_->AddObserver(vtkCommand::WindowFrameEvent, this, &Viewport::onFrame);
  interactor_->AddObserver(vtkCommand::RenderEvent, this, &Viewport::onRenderRequest);

  grains_ = vtkSmartPointer<vtkPolyData>::New();
  grains_->SetPoints(vtkSmartPointer<vtkPoints>::New());
  sphere_ = vtkSmartPointer<vtkSphereSource>::New();
  sphere_->SetRadius(1.0);  // scaled by the `radius` array
  glyphs_ = vtkSmartPointer<vtkGlyph3DMapper>::New();
  glyphs_->SetInputData(grains_);
  glyphs_->SetSourceConnection(sphere_->GetOutputPort());
  glyphs_->SetScaleArray("radius");
  glyphs_->SetScaleModeToScaleByMagnitude();
  glyphs_->SetScaleFactor(1.0);
  glyphs_->OrientOff();
  glyphs_->ScalarVisibilityOn();
  glyphs_->SetScalarModeToUsePointFieldData();
  splats_ = vtkSmartPointer<vtkPointGaussianMapper>::New();
  splats_->SetInputData(grains_);
  splats_->SetScaleArray("radius");
  splats_->SetScaleFactor(1.0);
  splats_->EmissiveOff();
  splats_->ScalarVisibilityOn();
  splats_->SetScalarModeToUsePointFieldData();
  // A disc shaded like a sphere lit from the viewer.
  splats_->SetSplatShaderCode(
      "//VTK::Color::Impl\n"
      "float dist = dot(offsetVCVSOutput.xy, offsetVCVSOutput.xy);\n"
      "if (dist > 1.0) { discard; }\n"
      "float shade = sqrt(1.0 - dist);\n"
      "ambientColor *= 0.35 + 0.65 * shade;\n"
      "diffuseColor *= 0.35 + 0.65 * shade;\n");
  wheelTimer_ = new QTimer(this);
  wheelTimer_->setSingleShot(true);
  wheelTimer_->setInterval(400);
  connect(wheelTimer_, &QTimer::timeout, this, [this] { setInteractiveMapper(false); });
  grainActor_ = vtkSmartPointer<vtkActor>::New();
  grainActor_->SetMapper(glyphs_);
  grainActor_->GetProperty()->SetSpecular(0.25);
  grainActor_->GetProperty()->SetSpecularPower(20);
  renderer_->AddActor(grainActor_);

  speedLut_ = vtkSmartPointer<vtkLookupTable>::New();
  speedLut_->SetHueRange(0.667, 0.0);
  speedLut_->Build();
  regionLut_ = vtkSmartPointer<vtkLookupTable>::New();
  regionLut_->SetNumberOfTableValues(3);
  regionLut_->SetTableRange(0, 2);
  regionLut_->SetTableValue(0, 0.20, 0.45, 0.80, 1);
  regionLut_->SetTableValue(1, 0.95, 0.55, 0.10, 1);
  regionLut_->SetTableValue(2, 0.30, 0.65, 0.30, 1);
  regionLut_->IndexedLookupOn();
  regionLut_->SetAnnotation(vtkVariant(0), "funnel");
  regionLut_->SetAnnotation(vtkVariant(1), "stream");
  regionLut_->SetAnnotation(vtkVariant(2), "pile");
  legend_ = vtkSmartPointer<vtkScalarBarActor>::New();
  legend_->SetNumberOfLabels(5);
  legend_->SetLabelFormat("%.3g");
  // Fixed font sizes (VTK otherwise scales the text with the bar, and the
  // title, wider than the bar, spread over the top label); the labels sit
  // right of the bar, the title above it with a gap, on a light backing.
  legend_->UnconstrainedFontSizeOn();
  legend_->SetVerticalTitleSeparation(10);
  legend_->SetBarRatio(0.25);
  legend_->SetTextPad(4);
  legend_->SetWidth(0.16);
  legend_->SetHeight(0.5);
  legend_->SetPosition(0.82, 0.2);
  legend_->SetMaximumWidthInPixels(130);
  legend_->DrawBackgroundOn();
  legend_->GetBackgroundProperty()->SetColor(1, 1, 1);
  legend_->GetBackgroundProperty()->SetOpacity(0.6);
  for (vtkTextProperty* t : {legend_->GetTitleTextProperty(), legend_->GetLabelTextProperty(), legend_->GetAnnotationTextProperty()}) {
    t->SetColor(0.1, 0.1, 0.1);
    t->ShadowOff();
    t->ItalicOff();
    t->SetFontSize(13);
  }
  legend_->GetTitleTextProperty()->BoldOn();
  legend_->GetTitleTextProperty()->SetFontSize(14);
  legend_->VisibilityOff();
  renderer_->AddViewProp(legend_);

  funnelActor_ = vtkSmartPointer<vtkActor>::New();
  funnelActor_->GetProperty()->SetColor(0.50, 0.56, 0.64);
  funnelActor_->GetProperty()->SetOpacity(0.25);
  funnelActor_->GetProperty()->SetSpecular(0.1);
  // Blended in the opaque pass after the grains (actors render in the order
  // added): VTK's order-independent translucency pass left stale pixels of
  // earlier frames inside the funnel when rendering into Qt's framebuffer.
  funnelActor_->ForceOpaqueOn();
  funnelActor_->GetProperty()->BackfaceCullingOn();
  floorActor_ = vtkSmartPointer<vtkActor>::New();
  floorActor_->GetProperty()->SetColor(0.80, 0.78, 0.74);
  floorActor_->GetProperty()->SetAmbient(0.55);
  floorActor_->GetProperty()->SetDiffuse(0.45);
  renderer_->AddActor(floorActor_);
  renderer_->AddActor(funnelActor_);
  updateColouring();
}

Viewport::~Viewport() {
  // Release VTK's GL resources while the context still exists.
  if (initialised_) {
    makeCurrent();
    window_->Finalize();
    doneCurrent();
  }
  window_->RemoveAllObservers();
  interactor_->RemoveAllObservers();
}

void Viewport::setSceneGeometry(const io::TriangleMesh& mesh) {
  auto funnel = meshPart(mesh, 0);
  funnelSurface_ = funnel;
  auto normals = vtkSmartPointer<vtkPolyDataNormals>::New();
  normals->SetInputData(funnel);
  normals->SetFeatureAngle(60);
  normals->Update();
  auto funnelMapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  funnelMapper->SetInputConnection(normals->GetOutputPort());
  funnelActor_->SetMapper(funnelMapper);
  auto floor = meshPart(mesh, 1);
  auto floorNormals = vtkSmartPointer<vtkFloatArray>::New();  // up, whatever the winding
  floorNormals->SetNumberOfComponents(3);
  for (vtkIdType i = 0; i < floor->GetNumberOfPoints(); ++i) floorNormals->InsertNextTuple3(0, 0, 1);
  floor->GetPointData()->SetNormals(floorNormals);
  auto floorMapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  floorMapper->SetInputData(floor);
  floorActor_->SetMapper(floorMapper);
  // The camera frames the funnel and the ground under it, not the whole floor.
  funnel->ComputeBounds();
  if (funnel->GetNumberOfCells() > 0) {
    funnel->GetBounds(geometryBounds_);
    geometryBounds_[4] = 0.0;
  }
  update();
}

void Viewport::setGrains(vtkPolyData* grains) {
  if (grains)
    grains_->ShallowCopy(grains);
  else
    grains_->Initialize();
  if (!grains_->GetPoints()) grains_->SetPoints(vtkSmartPointer<vtkPoints>::New());
  grains_->Modified();
  updateGlyphResolution();
  setInteractiveMapper(dragging_);  // the sphere count may have crossed the splat threshold
  if (colourBy_ == ColourBy::Speed) updateColouring();
  update();
}

vtkPolyData* Viewport::grains() const { return grains_; }
int Viewport::sphereCount() const { return int(grains_->GetNumberOfPoints()); }
vtkRenderer* Viewport::renderer() const { return renderer_; }
double Viewport::funnelOpacity() const { return funnelActor_->GetProperty()->GetOpacity(); }
vtkPolyData* Viewport::funnelSurface() const { return funnelSurface_; }

void Viewport::updateGlyphResolution() {
  // Fewer facets for large sets keep llvmpipe interactive (docs/gui.md).
  const vtkIdType n = grains_->GetNumberOfPoints();
  const int theta = n > 200000 ? 6 : n > 50000 ? 8 : 12;
  const int phi = n > 200000 ? 4 : n > 50000 ? 6 : 8;
  if (sphere_->GetThetaResolution() != theta || sphere_->GetPhiResolution() != phi) {
    sphere_->SetThetaResolution(theta);
    sphere_->SetPhiResolution(phi);
  }
}

void Viewport::setColourBy(ColourBy by) {
  colourBy_ = by;
  updateColouring();
  update();
}

void Viewport::updateColouring() {
  switch (colourBy_) {
    case ColourBy::Layer:
      glyphs_->SelectColorArray("rgb");
      glyphs_->SetColorModeToDirectScalars();
      splats_->SelectColorArray("rgb");
      splats_->SetColorModeToDirectScalars();
      legend_->VisibilityOff();
      break;
    case ColourBy::Speed: {
      double maxSpeed = 0.1;
      if (vtkDataArray* s = grains_->GetPointData()->GetArray("speed")) maxSpeed = std::max(1e-3, s->GetRange()[1]);
      speedLut_->SetTableRange(0, maxSpeed);
      splats_->SelectColorArray("speed");
      splats_->SetColorModeToMapScalars();
      splats_->SetLookupTable(speedLut_);
      splats_->UseLookupTableScalarRangeOn();
      glyphs_->SelectColorArray("speed");
      glyphs_->SetColorModeToMapScalars();
      glyphs_->SetLookupTable(speedLut_);
      glyphs_->UseLookupTableScalarRangeOn();
      legend_->SetLookupTable(speedLut_);
      legend_->SetTitle("speed (m/s)");
      legend_->DrawBackgroundOn();
      legend_->VisibilityOn();
      break;
    }
    case ColourBy::Region:
      splats_->SelectColorArray("region");
      splats_->SetColorModeToMapScalars();
      splats_->SetLookupTable(regionLut_);
      splats_->UseLookupTableScalarRangeOn();
      glyphs_->SelectColorArray("region");
      glyphs_->SetColorModeToMapScalars();
      glyphs_->SetLookupTable(regionLut_);
      glyphs_->UseLookupTableScalarRangeOn();
      legend_->SetLookupTable(regionLut_);
      legend_->SetTitle("region");
      legend_->DrawBackgroundOff();  // VTK puts the annotations left of the bar, outside the backing
      legend_->VisibilityOn();
      break;
  }
}

void Viewport::resetCamera() {
  double b[6];
  std::copy(std::begin(geometryBounds_), std::end(geometryBounds_), b);
  const double gb[6] = {grains_->GetBounds()[0], grains_->GetBounds()[1], grains_->GetBounds()[2],
                        grains_->GetBounds()[3], grains_->GetBounds()[4], grains_->GetBounds()[5]};
  if (grains_->GetNumberOfPoints() > 0)
    for (int k = 0; k < 3; ++k) {
      b[2 * k] = std::min(b[2 * k], gb[2 * k]);
      b[2 * k + 1] = std::max(b[2 * k + 1], gb[2 * k + 1]);
    }
  vtkCamera* cam = renderer_->GetActiveCamera();
  const double c[3] = {(b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2};
  cam->SetFocalPoint(c);
  cam->SetPosition(c[0], c[1] - 1.0, c[2] + 0.55);
  cam->SetViewUp(0, 0, 1);
  renderer_->ResetCamera(b);
  cam->Zoom(1.15);
  renderer_->ResetCameraClippingRange();
  userCamera_ = false;
  update();
}

void Viewport::setLive(bool live) {
  live_ = live;
  setInteractiveMapper(dragging_);
}

void Viewport::setInteractiveMapper(bool on) {
  dragging_ = on;
  on = (on || live_) && sphereCount() > kInteractiveSplatSpheres;
  if (on == splatting_) return;
  splatting_ = on;
  if (on) grainActor_->SetMapper(splats_);
  else grainActor_->SetMapper(glyphs_);
  update();
}

double Viewport::measureFrameRate(int frames, bool interactive) {
  if (frames <= 0) return 0;
  const bool was = dragging_;
  splatting_ = interactive;
  grainActor_->SetMapper(interactive ? static_cast<vtkMapper*>(splats_) : static_cast<vtkMapper*>(glyphs_));
  makeCurrent();
  QOpenGLFunctions* f = context()->functions();
  paintGL();  // first frame builds the glyph buffers: not timed
  f->glFinish();
  QElapsedTimer timer;
  timer.start();
  for (int i = 0; i < frames; ++i) {
    renderer_->GetActiveCamera()->Azimuth(360.0 / frames);
    paintGL();
    f->glFinish();
  }
  const double s = double(timer.nsecsElapsed()) * 1e-9;
  doneCurrent();
  splatting_ = interactive;  // the mapper now set; the next line puts back the one the state asks for
  setInteractiveMapper(was);
  return frames / std::max(s, 1e-9);
}

void Viewport::initializeGL() {
  window_->SetOwnContext(false);
  window_->SetFrameBlitModeToBlitToCurrent();
  window_->SetReadyForRendering(false);
  window_->SetIsCurrent(true);
  const qreal dpr = devicePixelRatioF();
  window_->SetSize(std::max(1, int(std::lround(width() * dpr))), std::max(1, int(std::lround(height() * dpr))));
  window_->OpenGLInitContext();
  interactor_->Initialize();
  initialised_ = true;
  QOpenGLFunctions* f = context()->functions();
  const auto* r = reinterpret_cast<const char*>(f->glGetString(GL_RENDERER));
  const auto* v = reinterpret_cast<const char*>(f->glGetString(GL_VERSION));
  glRenderer_ = QString("%1 (OpenGL %2)").arg(r ? r : "?", v ? v : "?");
  emit glReady(glRenderer_);
}

void Viewport::resizeGL(int w, int h) {
  const qreal dpr = devicePixelRatioF();
  const int pw = std::max(1, int(std::lround(w * dpr))), ph = std::max(1, int(std::lround(h * dpr)));
  interactor_->UpdateSize(pw, ph);  // also resizes the render window
  window_->SetSize(pw, ph);
  if (!userCamera_) resetCamera();  // keep framing the scene until the user moves the camera
}

void Viewport::paintGL() {
  if (!initialised_) return;
  inPaint_ = true;
  const qreal dpr = devicePixelRatioF();
  const int pw = std::max(1, int(std::lround(width() * dpr))), ph = std::max(1, int(std::lround(height() * dpr)));
  if (window_->GetSize()[0] != pw || window_->GetSize()[1] != ph) {
    interactor_->UpdateSize(pw, ph);
    window_->SetSize(pw, ph);
  }
  QOpenGLExtraFunctions* f = context()->extraFunctions();
  // Qt's framebuffer is the draw target; clear all of it ourselves so that no
  // stale pixels survive outside VTK's viewport.
  f->glBindFramebuffer(GL_DRAW_FRAMEBUFFER, defaultFramebufferObject());
  f->glViewport(0, 0, pw, ph);
  f->glDisable(GL_SCISSOR_TEST);
  f->glClearColor(0.93f, 0.94f, 0.96f, 1.0f);
  f->glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  vtkOpenGLState* state = window_->GetState();
  state->Reset();
  state->ResetFramebufferBindings();
  state->Push();
  state->vtkglDepthFunc(GL_LEQUAL);
  window_->SetReadyForRendering(true);
  window_->Render();
  window_->SetReadyForRendering(false);
  state->Pop();
  inPaint_ = false;
}

void Viewport::onMakeCurrent(vtkObject*, unsigned long, void*) {
  if (!inPaint_) makeCurrent();
}

void Viewport::onIsCurrent(vtkObject*, unsigned long, void* callData) {
  auto* current = static_cast<bool*>(callData);
  *current = QOpenGLContext::currentContext() == context() && context() != nullptr;
}

void Viewport::onFrame(vtkObject*, unsigned long, void*) {
  if (!inPaint_) update();
}

void Viewport::onRenderRequest(vtkObject*, unsigned long, void*) { update(); }

void Viewport::setEventPosition(const QPointF& p, Qt::KeyboardModifiers m, bool repeat) {
  const qreal dpr = devicePixelRatioF();
  interactor_->SetEventInformationFlipY(int(std::lround(p.x() * dpr)), int(std::lround(p.y() * dpr)),
                                        (m & Qt::ControlModifier) ? 1 : 0, (m & Qt::ShiftModifier) ? 1 : 0, 0,
                                        repeat ? 1 : 0);
}

void Viewport::mousePressEvent(QMouseEvent* e) {
  userCamera_ = true;
  setInteractiveMapper(true);
  setEventPosition(e->position(), e->modifiers(), false);
  switch (e->button()) {
    case Qt::LeftButton: interactor_->InvokeEvent(vtkCommand::LeftButtonPressEvent, e); break;
    case Qt::MiddleButton: interactor_->InvokeEvent(vtkCommand::MiddleButtonPressEvent, e); break;
    case Qt::RightButton: interactor_->InvokeEvent(vtkCommand::RightButtonPressEvent, e); break;
    default: break;
  }
  e->accept();
}

void Viewport::mouseDoubleClickEvent(QMouseEvent* e) { mousePressEvent(e); }

void Viewport::mouseReleaseEvent(QMouseEvent* e) {
  setEventPosition(e->position(), e->modifiers(), false);
  switch (e->button()) {
    case Qt::LeftButton: interactor_->InvokeEvent(vtkCommand::LeftButtonReleaseEvent, e); break;
    case Qt::MiddleButton: interactor_->InvokeEvent(vtkCommand::MiddleButtonReleaseEvent, e); break;
    case Qt::RightButton: interactor_->InvokeEvent(vtkCommand::RightButtonReleaseEvent, e); break;
    default: break;
  }
  if (e->buttons() == Qt::NoButton) setInteractiveMapper(false);
  e->accept();
}

void Viewport::mouseMoveEvent(QMouseEvent* e) {
  setEventPosition(e->position(), e->modifiers(), false);
  interactor_->InvokeEvent(vtkCommand::MouseMoveEvent, e);
  e->accept();
}

void Viewport::wheelEvent(QWheelEvent* e) {
  setEventPosition(e->position(), e->modifiers(), false);
  userCamera_ = true;
  setInteractiveMapper(true);
  wheelTimer_->start();
  const int dy = e->angleDelta().y();
  if (dy > 0) interactor_->InvokeEvent(vtkCommand::MouseWheelForwardEvent, e);
  else if (dy < 0) interactor_->InvokeEvent(vtkCommand::MouseWheelBackwardEvent, e);
  e->accept();
}

void Viewport::keyPressEvent(QKeyEvent* e) {
  if (e->key() == Qt::Key_R) {
    resetCamera();
    e->accept();
    return;
  }
  QOpenGLWidget::keyPressEvent(e);
}

}  // namespace sp::ui
