#pragma once
// Funnel, feed and plate panel: outlet radius, top radius or half-angle, cone
// and cylinder heights, outlet height above the floor, wall thickness, gate
// opening time; the feed (fill mode, rate, source kind, drop height, radius
// and centre) and the plate (radius, centre). Units beside every field; invalid values are refused with a
// message naming the scene key; the preview follows every accepted edit.
#include <QDockWidget>

class QLabel;

namespace sp::ui {

class SceneDocument;
class SceneFields;

class FunnelDock : public QDockWidget {
  Q_OBJECT
 public:
  FunnelDock(SceneDocument* doc, QWidget* parent = nullptr);
  SceneFields* fields() const { return fields_; }
  QLabel* message() const { return message_; }

 private:
  SceneFields* fields_;
  QLabel* message_;
};

}  // namespace sp::ui
