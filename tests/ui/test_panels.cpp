// Panels: funnel edits reach the scene and the preview, invalid values are
// refused with nothing changed, a new layer adds grains of its colour.
#include <gtest/gtest.h>

#include <QComboBox>
#include <QDockWidget>
#include <QDoubleSpinBox>
#include <QMouseEvent>
#include <QSettings>
#include <QWheelEvent>
#include <QLabel>
#include <QTableWidget>
#include <QTest>
#include <cmath>

#include <vtkCamera.h>
#include <vtkDataArray.h>
#include <vtkRenderer.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>

#include "gui_test_util.h"
#include "ui/funnel_dock.h"
#include "ui/layers_dock.h"
#include "ui/materials_dock.h"
#include "ui/scene_document.h"
#include "ui/energy_dock.h"
#include "ui/spectra_dock.h"

namespace sp::ui::test {
namespace {

// Smallest distance from the funnel axis among the surface points: the outlet's inner rim.
double minFunnelRadius(Viewport* v) {
  vtkPolyData* pd = v->funnelSurface();
  double r = 1e9;
  for (vtkIdType i = 0; i < pd->GetNumberOfPoints(); ++i) {
    double p[3];
    pd->GetPoint(i, p);
    r = std::min(r, std::hypot(p[0], p[1]));
  }
  return r;
}

int spheresWithColour(vtkPolyData* grains, int r, int g, int b) {
  vtkDataArray* rgb = grains->GetPointData()->GetArray("rgb");
  if (!rgb) return -1;
  int n = 0;
  for (vtkIdType i = 0; i < rgb->GetNumberOfTuples(); ++i)
    if (int(rgb->GetComponent(i, 0)) == r && int(rgb->GetComponent(i, 1)) == g && int(rgb->GetComponent(i, 2)) == b) ++n;
  return n;
}

TEST(GuiPanels, MainWindowOpensWithTheDefaultScene) {
  auto w = makeWindow(QString());
  ASSERT_TRUE(w) << "no window / GL context under Xvfb";
  int expected = 0;
  for (const auto& g : w->document()->grains()) expected += int(g.clump.childOffsetsM.size());
  EXPECT_EQ(w->document()->scene().name, "default-funnel");
  EXPECT_EQ(w->viewport()->sphereCount(), expected);
  EXPECT_GT(expected, 1000);
  EXPECT_FALSE(w->viewport()->glRenderer().isEmpty());
  EXPECT_NEAR(w->viewport()->funnelOpacity(), 0.25, 1e-12);
  // Above the splat threshold, drags and live runs draw splats; at rest, glyphs.
  ASSERT_GT(expected, Viewport::kInteractiveSplatSpheres);
  Viewport* v = w->viewport();
  EXPECT_FALSE(v->splatting());
  const QPoint c = v->rect().center();
  QTest::mousePress(v, Qt::LeftButton, Qt::NoModifier, c);
  EXPECT_TRUE(v->splatting());
  QTest::mouseRelease(v, Qt::LeftButton, Qt::NoModifier, c);
  EXPECT_FALSE(v->splatting());
  v->setLive(true);
  EXPECT_TRUE(v->splatting());
  v->setLive(false);
  EXPECT_FALSE(v->splatting());
}

TEST(GuiPanels, EditingTheOutletRadiusChangesSceneAndPreview) {
  auto w = makeWindow();
  ASSERT_TRUE(w);
  auto* box = w->funnelDock()->findChild<QDoubleSpinBox*>("outletRadius");
  ASSERT_TRUE(box);
  const double r0 = w->document()->scene().funnel.outletRadiusM;
  const double rim0 = minFunnelRadius(w->viewport());
  EXPECT_NEAR(rim0, r0, 0.3e-3);  // inner rim at the outlet radius (rounded rim: within the wall's half thickness)
  box->setFocus();
  box->selectAll();
  QTest::keyClicks(box, "2");  // typing "2" -> 2 mm: the preview follows while typing
  EXPECT_NEAR(w->document()->scene().funnel.outletRadiusM, 2e-3, 1e-12);
  box->setValue(2.0);  // same value through the API
  EXPECT_NEAR(w->document()->scene().funnel.outletRadiusM, 2e-3, 1e-12);
  EXPECT_NEAR(minFunnelRadius(w->viewport()) - rim0, 2e-3 - r0, 1e-5);
  EXPECT_TRUE(w->funnelDock()->message()->isHidden());
  EXPECT_EQ(w->viewport()->sphereCount(), 4 * int(w->document()->grains().size()));
}

TEST(GuiPanels, AnInvalidValueIsRefusedAndNothingChanges) {
  auto w = makeWindow();
  ASSERT_TRUE(w);
  auto* box = w->funnelDock()->findChild<QDoubleSpinBox*>("outletRadius");
  ASSERT_TRUE(box);
  const Scene before = w->document()->scene();
  const auto grainsBefore = w->document()->grains().size();
  const double rimBefore = minFunnelRadius(w->viewport());
  const int spheresBefore = w->viewport()->sphereCount();
  box->setValue(50.0);  // 50 mm: wider than the top of the cone
  EXPECT_DOUBLE_EQ(w->document()->scene().funnel.outletRadiusM, before.funnel.outletRadiusM);
  EXPECT_EQ(w->document()->grains().size(), grainsBefore);
  EXPECT_DOUBLE_EQ(minFunnelRadius(w->viewport()), rimBefore);
  EXPECT_EQ(w->viewport()->sphereCount(), spheresBefore);
  QLabel* msg = w->funnelDock()->message();
  EXPECT_FALSE(msg->isHidden());
  EXPECT_TRUE(msg->text().contains("Refused")) << msg->text().toStdString();
  EXPECT_TRUE(msg->text().contains("funnel")) << msg->text().toStdString();
  // Leaving the field puts the scene's value back.
  emit box->editingFinished();
  EXPECT_NEAR(box->value(), before.funnel.outletRadiusM * 1e3, 1e-9);
  // A negative time step is refused in the materials panel too.
  auto* dt = w->materialsDock()->findChild<QDoubleSpinBox*>("timeStep");
  ASSERT_TRUE(dt);
  dt->setValue(0.0);
  EXPECT_DOUBLE_EQ(w->document()->scene().integration.timeStepS, before.integration.timeStepS);
}

// The feed and the plate: a plate scene's values show in the Funnel dock's
// fields, an edit reaches the scene, and a bad one is refused by its key.
TEST(GuiPanels, TheFeedAndPlateFieldsShowAndEditThePlateScene) {
  auto w = makeWindow(sourcePath("tests/ui/scenes/small_plate.json"));
  ASSERT_TRUE(w);
  QDockWidget* dock = w->funnelDock();
  auto* plate = dock->findChild<QDoubleSpinBox*>("plateRadius");
  auto* drop = dock->findChild<QDoubleSpinBox*>("dropHeight");
  auto* rate = dock->findChild<QDoubleSpinBox*>("insertionRate");
  auto* source = dock->findChild<QComboBox*>("sourceKind");
  auto* mode = dock->findChild<QComboBox*>("fillMode");
  ASSERT_TRUE(plate && drop && rate && source && mode);
  EXPECT_NEAR(plate->value(), 1.5, 1e-9);  // mm
  EXPECT_NEAR(drop->value(), 0.5, 1e-9);
  EXPECT_NEAR(rate->value(), 150, 1e-9);
  EXPECT_EQ(source->currentText(), "apex");
  EXPECT_EQ(mode->currentText(), "continuous");
  plate->setValue(2.0);
  EXPECT_NEAR(w->document()->scene().plate.radiusM, 2e-3, 1e-12);
  EXPECT_TRUE(w->funnelDock()->message()->isHidden());
  // a drop height the domain cannot hold is refused, naming the key
  const Scene before = w->document()->scene();
  drop->setValue(2000.0);  // 2 m: above the 1 m the key allows
  EXPECT_DOUBLE_EQ(w->document()->scene().fill.source.dropHeightM, before.fill.source.dropHeightM);
  QLabel* msg = w->funnelDock()->message();
  EXPECT_FALSE(msg->isHidden());
  EXPECT_TRUE(msg->text().contains("drop_height_m")) << msg->text().toStdString();
  emit drop->editingFinished();  // leaving the field puts the scene's value back
  EXPECT_NEAR(drop->value(), 0.5, 1e-9);
  // the funnel top needs a funnel, which this scene has not: refused, the apex stays
  source->setCurrentIndex(0);
  EXPECT_EQ(w->document()->scene().fill.source.kind, FillSourceKind::Apex);
  EXPECT_TRUE(msg->text().contains("fill.source") || msg->text().contains("funnel")) << "[" << msg->text().toStdString() << "] visible " << msg->isVisible();
  // a gate fill cannot feed an apex source either
  mode->setCurrentIndex(0);
  EXPECT_EQ(w->document()->scene().fill.mode, FillMode::Continuous);
}

TEST(GuiPanels, AddingALayerAddsGrainsOfTheNewColour) {
  auto w = makeWindow();
  ASSERT_TRUE(w);
  const int grains0 = int(w->document()->grains().size());
  const int rows0 = w->layersDock()->table()->rowCount();
  EXPECT_EQ(spheresWithColour(w->viewport()->grains(), 0, 200, 50), 0);
  ASSERT_TRUE(w->layersDock()->addLayer(QColor(0, 200, 50), 60, "green"));
  EXPECT_EQ(w->layersDock()->table()->rowCount(), rows0 + 1);
  EXPECT_EQ(int(w->document()->grains().size()), grains0 + 60);
  EXPECT_EQ(spheresWithColour(w->viewport()->grains(), 0, 200, 50), 4 * 60);
  // The new layer sits on top: its grains are above all others.
  double zNewMin = 1e9, zOldMax = -1e9;
  for (const auto& g : w->document()->grains()) {
    if (g.layer == rows0) zNewMin = std::min(zNewMin, g.positionM.z);
    else zOldMax = std::max(zOldMax, g.positionM.z);
  }
  EXPECT_GT(zNewMin, zOldMax - 1e-3);
  // A new colour from the picker recolours the layer's grains.
  ASSERT_TRUE(w->layersDock()->setLayerColour(rows0, QColor(10, 20, 240)));
  EXPECT_EQ(spheresWithColour(w->viewport()->grains(), 0, 200, 50), 0);
  EXPECT_EQ(spheresWithColour(w->viewport()->grains(), 10, 20, 240), 4 * 60);
  // A grain count that is not a number is refused in the table.
  w->layersDock()->table()->item(rows0, 2)->setText("many");
  QTest::qWait(10);
  EXPECT_EQ(w->document()->scene().fill.layers[size_t(rows0)].grainCount, 60);
  EXPECT_TRUE(w->layersDock()->message()->text().contains("grain_count")) << w->layersDock()->message()->text().toStdString();
  EXPECT_EQ(w->layersDock()->table()->item(rows0, 2)->text(), "60");
  // A valid count is taken (deferred to the event loop).
  w->layersDock()->table()->item(rows0, 2)->setText("80");
  QTest::qWait(10);
  EXPECT_EQ(w->document()->scene().fill.layers[size_t(rows0)].grainCount, 80);
  EXPECT_EQ(spheresWithColour(w->viewport()->grains(), 10, 20, 240), 4 * 80);
  ASSERT_TRUE(w->layersDock()->setLayerColour(rows0, QColor(0, 200, 50)));
  // Reorder and remove.
  ASSERT_TRUE(w->layersDock()->moveLayer(rows0, -1));
  EXPECT_EQ(w->document()->scene().fill.layers[size_t(rows0 - 1)].name, "green");
  ASSERT_TRUE(w->layersDock()->removeLayer(rows0 - 1));
  EXPECT_EQ(int(w->document()->grains().size()), grains0);
  EXPECT_EQ(spheresWithColour(w->viewport()->grains(), 0, 200, 50), 0);
}

TEST(GuiPanels, StableStepIsShownAndExceedingItWarns) {
  auto w = makeWindow();
  ASSERT_TRUE(w);
  const double stable = w->document()->model().stability.stableStepS;
  ASSERT_GT(stable, 0);
  EXPECT_TRUE(w->materialsDock()->stableStep()->text().contains("µs"));
  EXPECT_TRUE(w->materialsDock()->warning()->isHidden());
  // Warn policy, then a step twice the estimate: accepted with a warning.
  Scene s = w->document()->scene();
  s.integration.policy = TimeStepPolicy::Warn;
  s.integration.timeStepS = 2 * stable;
  ASSERT_TRUE(w->document()->trySet(s).empty());
  EXPECT_FALSE(w->materialsDock()->warning()->isHidden());
  EXPECT_TRUE(w->materialsDock()->warning()->text().contains("exceeds")) << w->materialsDock()->warning()->text().toStdString();
}

TEST(GuiPanels, MouseRotatesWheelZoomsAndRResets) {
  auto w = makeWindow();
  ASSERT_TRUE(w);
  Viewport* v = w->viewport();
  vtkCamera* cam = v->renderer()->GetActiveCamera();
  double p0[3], p1[3], p2[3];
  v->resetCamera();
  cam->GetPosition(p0);
  const QPointF c = QRectF(v->rect()).center();
  QTest::mousePress(v, Qt::LeftButton, Qt::NoModifier, c.toPoint());
  for (int i = 1; i <= 6; ++i) {
    const QPointF p = c + QPointF(10.0 * i, 3.0 * i);
    QMouseEvent move(QEvent::MouseMove, p, v->mapToGlobal(p), Qt::NoButton, Qt::LeftButton, Qt::NoModifier);
    QApplication::sendEvent(v, &move);
  }
  QTest::mouseRelease(v, Qt::LeftButton, Qt::NoModifier, (c + QPointF(60, 18)).toPoint());
  cam->GetPosition(p1);
  EXPECT_GT(std::hypot(p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]), 1e-4) << "a left drag must rotate the camera";
  const double d1 = cam->GetDistance();
  QWheelEvent wheel(c, v->mapToGlobal(c), QPoint(), QPoint(0, 120), Qt::NoButton, Qt::NoModifier, Qt::NoScrollPhase, false);
  QApplication::sendEvent(v, &wheel);
  EXPECT_LT(cam->GetDistance(), d1) << "wheel forward zooms in";
  QTest::keyClick(v, Qt::Key_R);
  cam->GetPosition(p2);
  EXPECT_NEAR(std::hypot(p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]), 0.0, 1e-9) << "R resets the view";
}

TEST(GuiPanels, DockLayoutIsSavedAndRestored) {
  QSettings().clear();
  MainWindowOptions o;
  o.errorDialogs = false;
  o.restoreLayout = true;
  {
    MainWindow w(o);
    w.show();
    ASSERT_TRUE(QTest::qWaitForWindowExposed(&w, 10000));
    w.spectraDock()->hide();
    w.close();
  }
  {
    MainWindow w(o);
    w.show();
    ASSERT_TRUE(QTest::qWaitForWindowExposed(&w, 10000));
    EXPECT_TRUE(w.spectraDock()->isHidden());
    EXPECT_FALSE(w.energyDock()->isHidden());
    w.restoreDefaultLayout();
    EXPECT_FALSE(w.spectraDock()->isHidden());
  }
  QSettings().clear();
}

}  // namespace
}  // namespace sp::ui::test
