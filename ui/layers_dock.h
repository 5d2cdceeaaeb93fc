#pragma once
// Coloured layers panel: one row per layer of the funnel fill (name, colour,
// grain count, or thickness in the funnel). Add, remove and reorder; a
// double click on a colour opens the colour picker. The preview shows the
// layers in the funnel before the run.
#include <QColor>
#include <QDockWidget>

#include "solver/scene.h"

class QLabel;
class QTableWidget;
class QTableWidgetItem;

namespace sp::ui {

class SceneDocument;

class LayersDock : public QDockWidget {
  Q_OBJECT
 public:
  LayersDock(SceneDocument* doc, QWidget* parent = nullptr);

  QTableWidget* table() const { return table_; }
  QLabel* message() const { return message_; }
  /// Appends a layer; returns false (and shows why) when the scene refuses it.
  bool addLayer(const QColor& colour, int grainCount, const QString& name = {});
  bool removeLayer(int row);
  bool moveLayer(int row, int delta);
  bool setLayerColour(int row, const QColor& colour);

 private:
  void refresh();
  void onItemChanged(QTableWidgetItem* item);
  void onCellDoubleClicked(int row, int column);
  bool apply(const Scene& candidate);

  SceneDocument* doc_;
  QTableWidget* table_;
  QLabel* message_;
  bool refreshing_ = false;
};

}  // namespace sp::ui
