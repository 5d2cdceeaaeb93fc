#include "ui/funnel_dock.h"

#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QGroupBox>
#include <QLabel>
#include <QScrollArea>
#include <QVBoxLayout>
#include <cmath>
#include <numbers>

#include "ui/scene_document.h"
#include "ui/scene_fields.h"

namespace sp::ui {

FunnelDock::FunnelDock(SceneDocument* doc, QWidget* parent) : QDockWidget("Funnel, feed and plate", parent) {
  setObjectName("funnelDock");
  auto* body = new QWidget;
  auto* layout = new QVBoxLayout(body);
  auto* form = new QFormLayout;
  message_ = new QLabel;
  message_->setObjectName("funnelMessage");
  message_->setWordWrap(true);
  message_->setStyleSheet("color: #a01010;");
  message_->setVisible(false);
  fields_ = new SceneFields(doc, message_, this);
  constexpr double mm = 1e3;
  form->addRow(fields_->addBool("funnelEnabled", "funnel present", [](const Scene& s) { return s.funnel.enabled ? 1.0 : 0.0; },
                                [](Scene& s, double v) { s.funnel.enabled = v != 0; }));
  form->addRow("Outlet radius", fields_->addDouble(
                                    "outletRadius", 0.0, 1000.0, 3, mm, "mm",
                                    [](const Scene& s) { return s.funnel.outletRadiusM; },
                                    [](Scene& s, double v) { s.funnel.outletRadiusM = v; },
                                    "funnel.outlet_radius_m: inner radius at the outlet"));
  form->addRow("Top radius", fields_->addDouble(
                                 "topRadius", 0.0, 1000.0, 3, mm, "mm", [](const Scene& s) { return s.funnel.topRadiusM; },
                                 [](Scene& s, double v) { s.funnel.topRadiusM = v; },
                                 "funnel.top_radius_m: inner radius at the top of the cone"));
  form->addRow("Half-angle", fields_->addDouble(
                                 "halfAngle", 0.0, 89.9, 2, 1.0, "°", [](const Scene& s) { return s.funnel.halfAngleDeg(); },
                                 [](Scene& s, double deg) {
                                   s.funnel.topRadiusM =
                                       s.funnel.outletRadiusM + s.funnel.coneHeightM * std::tan(deg * std::numbers::pi / 180.0);
                                 },
                                 "cone half-angle from the axis; editing it sets the top radius"));
  form->addRow("Cone height", fields_->addDouble(
                                  "coneHeight", 0.0, 1000.0, 3, mm, "mm", [](const Scene& s) { return s.funnel.coneHeightM; },
                                  [](Scene& s, double v) { s.funnel.coneHeightM = v; }, "funnel.cone_height_m: outlet to top of the cone"));
  form->addRow("Cylinder height", fields_->addDouble(
                                      "cylinderHeight", 0.0, 1000.0, 3, mm, "mm",
                                      [](const Scene& s) { return s.funnel.cylinderHeightM; },
                                      [](Scene& s, double v) { s.funnel.cylinderHeightM = v; },
                                      "funnel.cylinder_height_m: straight section above the cone"));
  form->addRow("Outlet above floor", fields_->addDouble(
                                         "outletHeight", 0.0, 1000.0, 3, mm, "mm",
                                         [](const Scene& s) { return s.funnel.outletHeightM; },
                                         [](Scene& s, double v) { s.funnel.outletHeightM = v; },
                                         "funnel.outlet_height_m: outlet plane above the floor"));
  form->addRow("Wall thickness", fields_->addDouble(
                                     "wallThickness", 0.0, 100.0, 3, mm, "mm",
                                     [](const Scene& s) { return s.funnel.wallThicknessM; },
                                     [](Scene& s, double v) { s.funnel.wallThicknessM = v; }, "funnel.wall_thickness_m"));
  form->addRow("Gate opens at", fields_->addDouble(
                                    "gateTime", 0.0, 1e4, 4, 1.0, "s", [](const Scene& s) { return s.fill.gateOpenTimeS; },
                                    [](Scene& s, double v) { s.fill.gateOpenTimeS = v; },
                                    "fill.gate_open_time_s: grains settle under the closed gate until then"));
  layout->addLayout(form);

  // How grains arrive and what they land on: the feed (fill.mode, its rate
  // and source) and the base (plate): the slow-feed plate scenes need them.
  auto* feedBox = new QGroupBox("Feed and plate");
  auto* feed = new QFormLayout(feedBox);
  feed->addRow("Fill", fields_->addEnum<FillMode>(
                           "fillMode", io::kFillModes, [](const Scene& s) { return s.fill.mode; },
                           [](Scene& s, FillMode m) { s.fill.mode = m; },
                           "fill.mode: gate (the funnel filled, then opened) or continuous (grains inserted over the pour)"));
  feed->addRow("Feed rate", fields_->addDouble(
                                "insertionRate", 0.0, 1e7, 1, 1.0, "grains/s",
                                [](const Scene& s) { return s.fill.insertionRateGrainsPerS; },
                                [](Scene& s, double v) { s.fill.insertionRateGrainsPerS = v; },
                                "fill.insertion_rate_grains_per_s: the continuous feed (a layer may set its own)"));
  feed->addRow("Source", fields_->addEnum<FillSourceKind>(
                             "sourceKind", io::kFillSources, [](const Scene& s) { return s.fill.source.kind; },
                             [](Scene& s, FillSourceKind k) { s.fill.source.kind = k; },
                             "fill.source.kind: funnel-top (into the funnel) or apex (released at rest above the pile's top)"));
  feed->addRow("Drop height", fields_->addDouble(
                                  "dropHeight", 0.0, 10000.0, 3, mm, "mm",
                                  [](const Scene& s) { return s.fill.source.dropHeightM; },
                                  [](Scene& s, double v) { s.fill.source.dropHeightM = v; },
                                  "fill.source.drop_height_m: apex source, the gap between a released grain and the pile's top"));
  feed->addRow("Source radius", fields_->addDouble(
                                    "sourceRadius", 0.0, 1000.0, 3, mm, "mm",
                                    [](const Scene& s) { return s.fill.source.radiusM; },
                                    [](Scene& s, double v) { s.fill.source.radiusM = v; },
                                    "fill.source.radius_m: apex source, grains released in a disc of this radius"));
  feed->addRow("Source centre x", fields_->addDouble(
                                      "sourceX", -1000.0, 1000.0, 3, mm, "mm",
                                      [](const Scene& s) { return s.fill.source.centreXM; },
                                      [](Scene& s, double v) { s.fill.source.centreXM = v; }, "fill.source.centre_x_m"));
  feed->addRow("Source centre y", fields_->addDouble(
                                      "sourceY", -1000.0, 1000.0, 3, mm, "mm",
                                      [](const Scene& s) { return s.fill.source.centreYM; },
                                      [](Scene& s, double v) { s.fill.source.centreYM = v; }, "fill.source.centre_y_m"));
  feed->addRow("Plate radius", fields_->addDouble(
                                   "plateRadius", 0.0, 10000.0, 3, mm, "mm", [](const Scene& s) { return s.plate.radiusM; },
                                   [](Scene& s, double v) { s.plate.radiusM = v; },
                                   "plate.radius_m: a bounded floor whose rim grains fall from (0: the unbounded floor)"));
  feed->addRow("Plate centre x", fields_->addDouble(
                                     "plateX", -1000.0, 1000.0, 3, mm, "mm", [](const Scene& s) { return s.plate.centreXM; },
                                     [](Scene& s, double v) { s.plate.centreXM = v; }, "plate.centre_x_m"));
  feed->addRow("Plate centre y", fields_->addDouble(
                                     "plateY", -1000.0, 1000.0, 3, mm, "mm", [](const Scene& s) { return s.plate.centreYM; },
                                     [](Scene& s, double v) { s.plate.centreYM = v; }, "plate.centre_y_m"));
  layout->addWidget(feedBox);
  layout->addWidget(message_);
  layout->addStretch(1);
  // In a scroll area: the two groups are taller than the dock usually is,
  // and the window must not grow to fit them.
  auto* scroll = new QScrollArea;
  scroll->setWidgetResizable(true);
  scroll->setFrameShape(QFrame::NoFrame);
  scroll->setWidget(body);
  setWidget(scroll);
}

}  // namespace sp::ui
