// The Materials dock shows the scene's contact model as it is: every
// enumerated choice by its scene-file name (the dock once offered two
// tangential names and cast the list index to the enum, so the default
// scene's mindlin showed as "none" and choosing "none" set mindlin), every
// coefficient per pair, and a scene saved from the GUI resolves to the
// scene it loaded.
#include <gtest/gtest.h>

#include <QCheckBox>
#include <QComboBox>
#include <QDir>
#include <QDoubleSpinBox>
#include <cmath>

#include "gui_test_util.h"
#include "io/scene_enums.h"
#include "io/scene_json.h"
#include "ui/materials_dock.h"
#include "ui/scene_document.h"
#include "ui/scene_fields.h"

namespace sp::ui::test {
namespace {

template <class E>
void expectChoice(QWidget* dock, const char* name, const io::EnumTable<E>& table, E value) {
  auto* box = dock->findChild<QComboBox*>(name);
  ASSERT_TRUE(box) << name;
  ASSERT_EQ(box->count(), int(table.size())) << name << ": every choice of the scene format is offered";
  const int at = io::enumIndex(table, value);
  EXPECT_EQ(box->currentIndex(), at) << name;
  EXPECT_EQ(box->currentText().toStdString(), std::string(table[size_t(at)].first)) << name;
}

void expectNumber(QWidget* dock, const QString& name, double value, double scale) {
  auto* box = dock->findChild<QDoubleSpinBox*>(name);
  ASSERT_TRUE(box) << name.toStdString();
  EXPECT_NEAR(box->value(), value * scale, 0.5 * std::pow(10.0, -box->decimals()) + 1e-12 * std::abs(value * scale))
      << name.toStdString();
}

const PairProperties& pairOf(const Scene& s, int i) { return i == 0 ? s.grainGrain : i == 1 ? s.grainFunnel : s.grainFloor; }

void expectDockShows(QWidget* d, const Scene& s) {
  expectChoice(d, "normalModel", io::kNormalModels, s.contact.normal);
  expectChoice(d, "dampingSource", io::kDampingSources, s.contact.damping);
  expectChoice(d, "tangentialModel", io::kTangentialModels, s.contact.tangential);
  expectChoice(d, "rollingModel", io::kRollingModels, s.contact.rolling);
  expectChoice(d, "integrator", io::kIntegrators, s.integration.scheme);
  expectChoice(d, "stepPolicy", io::kTimeStepPolicies, s.integration.policy);
  expectNumber(d, "elasticExponent", s.contact.elasticExponent, 1);
  expectNumber(d, "dampingExponent", s.contact.dampingExponent, 1);
  const char* pairs[] = {"grain_grain", "grain_funnel", "grain_floor"};
  for (int i = 0; i < 3; ++i) {
    const PairProperties& p = pairOf(s, i);
    expectNumber(d, QString("mu_%1").arg(pairs[i]), p.frictionCoefficient, 1);
    expectNumber(d, QString("en_%1").arg(pairs[i]), p.restitutionCoefficient, 1);
    expectNumber(d, QString("kt_%1").arg(pairs[i]), p.tangentialViscosityNsPerM, 1e3);
    expectNumber(d, QString("ktRatio_%1").arg(pairs[i]), p.tangentialStiffnessRatio, 1);
    expectNumber(d, QString("etaT_%1").arg(pairs[i]), p.tangentialDampingRatio, 1);
    expectNumber(d, QString("muR_%1").arg(pairs[i]), p.rollingFriction, 1);
    expectNumber(d, QString("etaR_%1").arg(pairs[i]), p.rollingDampingRatio, 1);
  }
}

TEST(GuiMaterials, TheDockShowsEveryModelAndCoefficientOfTheDefaultAndPaperLawScenes) {
  ASSERT_TRUE(QDir().mkpath(outputDir()));  // (a fresh build may run this test first)
  for (const char* file : {"resources/scenes/default.json", "resources/scenes/paper-law.json"}) {
    SCOPED_TRACE(file);
    auto w = makeWindow(sourcePath(file));
    ASSERT_TRUE(w) << "no window / GL context under Xvfb";
    const io::SceneParse parsed = io::parseSceneFile(sourcePath(file).toStdString());
    ASSERT_TRUE(parsed.ok());
    EXPECT_EQ(io::sceneToJson(w->document()->scene()), io::sceneToJson(parsed.scene));
    expectDockShows(w->materialsDock(), w->document()->scene());
    if (QFileInfo(file).baseName() == "default") {  // a picture of the dock to look at (the test output folder)
      w->materialsDock()->setFloating(true);
      w->materialsDock()->resize(560, 960);
      w->materialsDock()->show();
      QTest::qWait(100);
      EXPECT_TRUE(w->materialsDock()->grab().save(QDir(outputDir()).filePath("materials_dock.png")));
    }
    // Saved from the GUI, the scene resolves to the one loaded.
    const QString saved = QDir(outputDir()).filePath(QString("materials_saved_%1.json").arg(QFileInfo(file).baseName()));
    ASSERT_TRUE(w->saveScene(saved).isEmpty());
    const io::SceneParse back = io::parseSceneFile(saved.toStdString());
    ASSERT_TRUE(back.ok()) << io::formatIssues(back.issues);
    EXPECT_EQ(io::sceneToJson(back.scene), io::sceneToJson(parsed.scene));
  }
}

TEST(GuiMaterials, ChoosingATangentialOrRollingModelSetsThatModel) {
  auto w = makeWindow(sourcePath("resources/scenes/default.json"));
  ASSERT_TRUE(w) << "no window / GL context under Xvfb";
  ASSERT_EQ(w->document()->scene().contact.tangential, TangentialModel::Mindlin);
  auto* tangential = w->materialsDock()->findChild<QComboBox*>("tangentialModel");
  auto* rolling = w->materialsDock()->findChild<QComboBox*>("rollingModel");
  ASSERT_TRUE(tangential && rolling);
  for (const auto& [name, value] : io::kTangentialModels) {
    tangential->setCurrentText(qstr(name));
    EXPECT_EQ(w->document()->scene().contact.tangential, value) << name;
  }
  for (const auto& [name, value] : io::kRollingModels) {
    rolling->setCurrentText(qstr(name));
    EXPECT_EQ(w->document()->scene().contact.rolling, value) << name;
  }
  // A coefficient edit reaches the scene.
  auto* muR = w->materialsDock()->findChild<QDoubleSpinBox*>("muR_grain_grain");
  ASSERT_TRUE(muR);
  muR->setValue(0.3);
  EXPECT_DOUBLE_EQ(w->document()->scene().grainGrain.rollingFriction, 0.3);
  expectDockShows(w->materialsDock(), w->document()->scene());
}

}  // namespace
}  // namespace sp::ui::test
