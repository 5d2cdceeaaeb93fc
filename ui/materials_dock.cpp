#include "ui/materials_dock.h"

#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QLabel>
#include <QScrollArea>
#include <QVBoxLayout>

#include "io/pair_coefficients.h"
#include "solver/contact_model.h"
#include "ui/scene_document.h"
#include "ui/scene_fields.h"

namespace sp::ui {
namespace {

Material& material(Scene& s, int i) { return i == 0 ? s.grainMaterial : i == 1 ? s.funnelMaterial : s.floorMaterial; }
const Material& material(const Scene& s, int i) {
  return i == 0 ? s.grainMaterial : i == 1 ? s.funnelMaterial : s.floorMaterial;
}
PairProperties& pair(Scene& s, int i) { return i == 0 ? s.grainGrain : i == 1 ? s.grainFunnel : s.grainFloor; }
const PairProperties& pair(const Scene& s, int i) { return i == 0 ? s.grainGrain : i == 1 ? s.grainFunnel : s.grainFloor; }

}  // namespace

// No "&" in the title: a tab bar reads it as a mnemonic (an underlined space,
// and the tab text elided to "Materials _con…").
MaterialsDock::MaterialsDock(SceneDocument* doc, QWidget* parent) : QDockWidget("Materials and contact", parent), doc_(doc) {
  setObjectName("materialsDock");
  auto* body = new QWidget;
  auto* layout = new QVBoxLayout(body);
  message_ = new QLabel;
  message_->setObjectName("materialsMessage");
  message_->setWordWrap(true);
  message_->setStyleSheet("color: #a01010;");
  message_->setVisible(false);
  fields_ = new SceneFields(doc, message_, this);

  auto* matBox = new QGroupBox("Materials");
  auto* mg = new QGridLayout(matBox);
  mg->addWidget(new QLabel("E (MPa)"), 0, 1);
  mg->addWidget(new QLabel("ν"), 0, 2);
  mg->addWidget(new QLabel("ρ (kg/m³)"), 0, 3);
  const char* matNames[] = {"grain", "funnel", "floor"};
  for (int i = 0; i < 3; ++i) {
    mg->addWidget(new QLabel(matNames[i]), i + 1, 0);
    mg->addWidget(fields_->addDouble(QString("E_%1").arg(matNames[i]), 1e-6, 1e6, 3, 1e-6, {},
                                     [i](const Scene& s) { return material(s, i).youngsModulusPa; },
                                     [i](Scene& s, double v) { material(s, i).youngsModulusPa = v; },
                                     QString("materials.%1.youngs_modulus_pa").arg(matNames[i])),
                  i + 1, 1);
    mg->addWidget(fields_->addDouble(QString("nu_%1").arg(matNames[i]), -1.0, 0.5, 3, 1.0, {},
                                     [i](const Scene& s) { return material(s, i).poissonRatio; },
                                     [i](Scene& s, double v) { material(s, i).poissonRatio = v; },
                                     QString("materials.%1.poisson_ratio").arg(matNames[i])),
                  i + 1, 2);
    mg->addWidget(fields_->addDouble(QString("rho_%1").arg(matNames[i]), 0.0, 1e6, 1, 1.0, {},
                                     [i](const Scene& s) { return material(s, i).densityKgPerM3; },
                                     [i](Scene& s, double v) { material(s, i).densityKgPerM3 = v; },
                                     QString("materials.%1.density_kg_per_m3").arg(matNames[i])),
                  i + 1, 3);
  }
  layout->addWidget(matBox);

  // The pairs' coefficients, one field per pair and coefficient, from the
  // table the parser and the validator read (io/pair_coefficients.h).
  const char* pairNames[] = {"grain_grain", "grain_funnel", "grain_floor"};
  const char* pairLabels[] = {"grain–grain", "grain–funnel", "grain–floor"};
  const char* groupTitles[] = {"Material pairs", "Tangential and rolling, per pair"};
  for (int group = 0; group < 2; ++group) {
    auto* box = new QGroupBox(groupTitles[group]);
    auto* grid = new QGridLayout(box);
    for (int i = 0; i < 3; ++i) grid->addWidget(new QLabel(pairLabels[i]), i + 1, 0);
    int column = 1;
    for (const io::PairCoefficient& c : io::kPairCoefficients) {
      if (c.guiGroup != group) continue;
      grid->addWidget(new QLabel(qstr(c.label)), 0, column);
      const auto member = c.member;
      for (int i = 0; i < 3; ++i) {
        const QString key = QString("pairs.%1.%2").arg(pairNames[i]).arg(qstr(c.key));
        const QString tip = key + ": " + QString::fromStdString(io::rangeDoc(c)) + (c.unit.empty() ? "" : " " + qstr(c.unit)) +
                            "; " + qstr(c.usedBy);
        grid->addWidget(fields_->addDouble(QString("%1_%2").arg(qstr(c.guiName)).arg(pairNames[i]),
                                           c.min * c.guiScale, c.guiMax * c.guiScale, c.guiDecimals, c.guiScale, {},
                                           [i, member](const Scene& s) { return pair(s, i).*member; },
                                           [i, member](Scene& s, double v) { pair(s, i).*member = v; }, tip),
                        i + 1, column);
      }
      ++column;
    }
    layout->addWidget(box);
  }

  auto* contactBox = new QGroupBox("Contact model");
  auto* cf = new QFormLayout(contactBox);
  cf->addRow("Normal", fields_->addEnum<NormalModel>(
                           "normalModel", io::kNormalModels, [](const Scene& s) { return s.contact.normal; },
                           [](Scene& s, NormalModel v) {
                             s.contact.normal = v;
                             s.contact.elasticExponent = v == NormalModel::Hertz ? 1.5 : 1.0;
                           },
                           "contact.normal (sets the elastic exponent: 1.5 hertz, 1 linear)"));
  cf->addRow("Elastic exponent β", fields_->addDouble(
                                       "elasticExponent", 0.5, 3.0, 3, 1.0, {},
                                       [](const Scene& s) { return s.contact.elasticExponent; },
                                       [](Scene& s, double v) { s.contact.elasticExponent = v; }, "contact.elastic_exponent"));
  cf->addRow("Damping source", fields_->addEnum<DampingSource>(
                                   "dampingSource", io::kDampingSources, [](const Scene& s) { return s.contact.damping; },
                                   [](Scene& s, DampingSource v) { s.contact.damping = v; },
                                   "contact.damping: paper (k_α from Δt, as printed) or calibrated restitution"));
  cf->addRow("Damping exponent α", fields_->addDouble(
                                       "dampingExponent", 0.0, 3.0, 3, 1.0, {},
                                       [](const Scene& s) { return s.contact.dampingExponent; },
                                       [](Scene& s, double v) { s.contact.dampingExponent = v; }, "contact.damping_exponent"));
  cf->addRow("Tangential", fields_->addEnum<TangentialModel>(
                               "tangentialModel", io::kTangentialModels, [](const Scene& s) { return s.contact.tangential; },
                               [](Scene& s, TangentialModel v) { s.contact.tangential = v; },
                               "contact.tangential: regularised-coulomb (the paper's), mindlin (Hertz-Mindlin springs with "
                               "history), linear-spring, none"));
  cf->addRow("Rolling resistance", fields_->addEnum<RollingModel>(
                                       "rollingModel", io::kRollingModels, [](const Scene& s) { return s.contact.rolling; },
                                       [](Scene& s, RollingModel v) { s.contact.rolling = v; },
                                       "contact.rolling: none, constant-torque, epsd (elastic-plastic spring-dashpot)"));
  cf->addRow(fields_->addBool("clampAttraction", "no attraction (clamp f_n ≥ 0)",
                              [](const Scene& s) { return s.contact.clampAttraction ? 1.0 : 0.0; },
                              [](Scene& s, double v) { s.contact.clampAttraction = v != 0; }, "contact.clamp_attraction"));
  layout->addWidget(contactBox);

  auto* intBox = new QGroupBox("Integration");
  auto* inf = new QFormLayout(intBox);
  inf->addRow("Integrator", fields_->addEnum<Integrator>(
                                "integrator", io::kIntegrators, [](const Scene& s) { return s.integration.scheme; },
                                [](Scene& s, Integrator v) { s.integration.scheme = v; }, "integration.integrator"));
  inf->addRow("Time step Δt", fields_->addDouble(
                                  "timeStep", 0.0, 1e6, 4, 1e6, "µs", [](const Scene& s) { return s.integration.timeStepS; },
                                  [](Scene& s, double v) { s.integration.timeStepS = v; }, "integration.time_step_s"));
  stable_ = new QLabel;
  stable_->setObjectName("stableStep");
  stable_->setWordWrap(true);
  inf->addRow("Stable Δt", stable_);
  inf->addRow("When Δt exceeds it", fields_->addEnum<TimeStepPolicy>(
                                        "stepPolicy", io::kTimeStepPolicies, [](const Scene& s) { return s.integration.policy; },
                                        [](Scene& s, TimeStepPolicy v) { s.integration.policy = v; },
                                        "integration.time_step_policy"));
  inf->addRow("Duration", fields_->addDouble(
                              "duration", 0.0, 1e4, 4, 1.0, "s", [](const Scene& s) { return s.integration.durationS; },
                              [](Scene& s, double v) { s.integration.durationS = v; }, "integration.duration_s"));
  inf->addRow("Sample interval", fields_->addDouble(
                                     "sampleInterval", 0.0, 1e6, 3, 1e6, "µs",
                                     [](const Scene& s) { return s.integration.sampleIntervalS; },
                                     [](Scene& s, double v) { s.integration.sampleIntervalS = v; }, "integration.sample_interval_s"));
  inf->addRow("Frame interval", fields_->addDouble(
                                    "frameInterval", 0.0, 1e4, 2, 1e3, "ms",
                                    [](const Scene& s) { return s.integration.frameIntervalS; },
                                    [](Scene& s, double v) { s.integration.frameIntervalS = v; }, "integration.frame_interval_s"));
  warning_ = new QLabel;
  warning_->setObjectName("stepWarning");
  warning_->setWordWrap(true);
  warning_->setStyleSheet("color: #a01010; font-weight: bold;");
  layout->addWidget(intBox);
  layout->addWidget(warning_);
  layout->addWidget(message_);
  layout->addStretch(1);

  auto* scroll = new QScrollArea;
  scroll->setWidget(body);
  scroll->setWidgetResizable(true);
  setWidget(scroll);
  connect(doc_, &SceneDocument::changed, this, &MaterialsDock::refreshStability);
  refreshStability();
}

void MaterialsDock::refreshStability() {
  const ResolvedModel& m = doc_->model();
  const double dt = doc_->scene().integration.timeStepS;
  const double stable = m.stability.stableStepS;
  stable_->setText(QString("≈ %1 µs (%2 %3, %4 steps per contact)")
                       .arg(stable * 1e6, 0, 'g', 4)
                       .arg(pairKindName(m.stability.limitingPair))
                       .arg(QString::fromStdString(m.stability.limitedBy))
                       .arg(doc_->scene().integration.minStepsPerContact, 0, 'g', 3));
  QStringList w;
  if (stable > 0 && dt > stable)
    w << QString("Δt = %1 µs exceeds the stable estimate %2 µs.").arg(dt * 1e6, 0, 'g', 4).arg(stable * 1e6, 0, 'g', 4);
  if (!m.refusal.empty()) w << "The run is refused: " + QString::fromStdString(m.refusal);
  for (const auto& s : m.warnings) w << QString::fromStdString(s);
  warning_->setText(w.join("\n"));
  warning_->setVisible(!w.isEmpty());
}

}  // namespace sp::ui
