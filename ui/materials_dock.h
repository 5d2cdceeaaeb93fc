#pragma once
// Materials and contact panel: the three materials (Young's modulus,
// Poisson ratio, density), the three material pairs (friction, restitution,
// tangential viscosity), the contact sub-models, the damping source, the
// integrator and the time step with the solver's stable-step estimate
// (resolveModel(...).stability.stableStepS) beside it and a warning when the
// step exceeds it.
#include <QDockWidget>

class QLabel;

namespace sp::ui {

class SceneDocument;
class SceneFields;

class MaterialsDock : public QDockWidget {
  Q_OBJECT
 public:
  MaterialsDock(SceneDocument* doc, QWidget* parent = nullptr);
  SceneFields* fields() const { return fields_; }
  QLabel* stableStep() const { return stable_; }
  QLabel* warning() const { return warning_; }

 private:
  void refreshStability();

  SceneDocument* doc_;
  SceneFields* fields_;
  QLabel* message_;
  QLabel* stable_;
  QLabel* warning_;
};

}  // namespace sp::ui
