#include "ui/funnel_dock.h"

#include <QCheckBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QLabel>
#include <QVBoxLayout>
#include <cmath>
#include <numbers>

#include "ui/scene_document.h"
#include "ui/scene_fields.h"

namespace sp::ui {

FunnelDock::FunnelDock(SceneDocument* doc, QWidget* parent) : QDockWidget("Funnel geometry", parent) {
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
  layout->addWidget(message_);
  layout->addStretch(1);
  setWidget(body);
}

}  // namespace sp::ui
