#include "ui/layers_dock.h"

#include <QColorDialog>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QPushButton>
#include <QTableWidget>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>

#include "ui/scene_document.h"

namespace sp::ui {
namespace {

enum Column { kName = 0, kColour = 1, kGrains = 2, kHeight = 3 };

QColor toQColor(const std::array<double, 3>& c) { return QColor::fromRgbF(float(c[0]), float(c[1]), float(c[2])); }
std::array<double, 3> fromQColor(const QColor& c) { return {c.redF(), c.greenF(), c.blueF()}; }

// Distinct colours for new layers (Okabe-Ito).
const QColor kNewLayerColours[] = {QColor("#009e73"), QColor("#cc79a7"), QColor("#e69f00"), QColor("#56b4e9"),
                                   QColor("#d55e00"), QColor("#0072b2"), QColor("#000000"), QColor("#f0e442")};

}  // namespace

LayersDock::LayersDock(SceneDocument* doc, QWidget* parent) : QDockWidget("Coloured layers", parent), doc_(doc) {
  setObjectName("layersDock");
  auto* body = new QWidget;
  auto* layout = new QVBoxLayout(body);
  table_ = new QTableWidget(0, 4);
  table_->setObjectName("layersTable");
  table_->setHorizontalHeaderLabels({"Name", "Colour", "Grains", "Thickness (mm)"});
  table_->horizontalHeader()->setSectionResizeMode(QHeaderView::Stretch);
  table_->verticalHeader()->setVisible(true);
  table_->setSelectionBehavior(QAbstractItemView::SelectRows);
  table_->setSelectionMode(QAbstractItemView::SingleSelection);
  table_->setToolTip("Layers fill the funnel from the outlet up, first row lowest. Grains: count (0: use the "
                     "thickness). Double-click a colour to change it.");
  layout->addWidget(table_);
  auto* buttons = new QHBoxLayout;
  auto* add = new QPushButton("Add");
  add->setObjectName("addLayer");
  auto* remove = new QPushButton("Remove");
  remove->setObjectName("removeLayer");
  auto* up = new QPushButton("Up");
  up->setObjectName("layerUp");
  auto* down = new QPushButton("Down");
  down->setObjectName("layerDown");
  for (auto* b : {add, remove, up, down}) buttons->addWidget(b);
  layout->addLayout(buttons);
  message_ = new QLabel;
  message_->setObjectName("layersMessage");
  message_->setWordWrap(true);
  message_->setStyleSheet("color: #a01010;");
  message_->setVisible(false);
  layout->addWidget(message_);
  setWidget(body);

  connect(add, &QPushButton::clicked, this, [this] {
    const auto& layers = doc_->scene().fill.layers;
    const int count = layers.empty() ? 500 : std::max(1, layers.back().grainCount);
    addLayer(kNewLayerColours[layers.size() % std::size(kNewLayerColours)], count);
  });
  connect(remove, &QPushButton::clicked, this, [this] { removeLayer(table_->currentRow()); });
  connect(up, &QPushButton::clicked, this, [this] { moveLayer(table_->currentRow(), -1); });
  connect(down, &QPushButton::clicked, this, [this] { moveLayer(table_->currentRow(), +1); });
  connect(table_, &QTableWidget::itemChanged, this, &LayersDock::onItemChanged);
  connect(table_, &QTableWidget::cellDoubleClicked, this, &LayersDock::onCellDoubleClicked);
  connect(doc_, &SceneDocument::changed, this, &LayersDock::refresh);
  refresh();
}

void LayersDock::refresh() {
  refreshing_ = true;
  const auto& layers = doc_->scene().fill.layers;
  const int current = table_->currentRow();
  table_->setRowCount(int(layers.size()));
  for (int r = 0; r < int(layers.size()); ++r) {
    const Layer& l = layers[size_t(r)];
    auto* name = new QTableWidgetItem(QString::fromStdString(l.name));
    auto* colour = new QTableWidgetItem(toQColor(l.colorRgb).name());
    colour->setFlags(colour->flags() & ~Qt::ItemIsEditable);
    colour->setBackground(toQColor(l.colorRgb));
    colour->setForeground(toQColor(l.colorRgb).lightnessF() > 0.5 ? Qt::black : Qt::white);
    auto* grains = new QTableWidgetItem(QString::number(l.grainCount));
    auto* height = new QTableWidgetItem(QString::number(l.heightM * 1e3, 'g', 6));
    table_->setItem(r, kName, name);
    table_->setItem(r, kColour, colour);
    table_->setItem(r, kGrains, grains);
    table_->setItem(r, kHeight, height);
  }
  if (current >= 0 && current < table_->rowCount()) table_->selectRow(current);
  refreshing_ = false;
}

bool LayersDock::apply(const Scene& candidate) {
  const auto issues = doc_->trySet(candidate);
  if (!issues.empty()) {
    message_->setText("Refused, the scene is unchanged: " + QString::fromStdString(io::formatIssues(issues)).trimmed());
    message_->setVisible(true);
    refresh();  // puts the scene's values back
    return false;
  }
  message_->clear();
  message_->setVisible(false);
  return true;
}

bool LayersDock::addLayer(const QColor& colour, int grainCount, const QString& name) {
  Scene s = doc_->scene();
  Layer l;
  l.name = name.isEmpty() ? "layer " + std::to_string(s.fill.layers.size() + 1) : name.toStdString();
  l.colorRgb = fromQColor(colour);
  l.grainCount = grainCount;
  s.fill.layers.push_back(l);
  const bool ok = apply(s);
  if (ok) table_->selectRow(table_->rowCount() - 1);
  return ok;
}

bool LayersDock::removeLayer(int row) {
  Scene s = doc_->scene();
  if (row < 0 || row >= int(s.fill.layers.size())) return false;
  s.fill.layers.erase(s.fill.layers.begin() + row);
  return apply(s);
}

bool LayersDock::moveLayer(int row, int delta) {
  Scene s = doc_->scene();
  const int to = row + delta;
  if (row < 0 || to < 0 || row >= int(s.fill.layers.size()) || to >= int(s.fill.layers.size())) return false;
  std::swap(s.fill.layers[size_t(row)], s.fill.layers[size_t(to)]);
  const bool ok = apply(s);
  if (ok) table_->selectRow(to);
  return ok;
}

bool LayersDock::setLayerColour(int row, const QColor& colour) {
  Scene s = doc_->scene();
  if (row < 0 || row >= int(s.fill.layers.size()) || !colour.isValid()) return false;
  s.fill.layers[size_t(row)].colorRgb = fromQColor(colour);
  return apply(s);
}

void LayersDock::onItemChanged(QTableWidgetItem* item) {
  if (refreshing_) return;
  Scene s = doc_->scene();
  const int r = item->row();
  if (r < 0 || r >= int(s.fill.layers.size())) return;
  Layer& l = s.fill.layers[size_t(r)];
  const QString text = item->text().trimmed();
  bool ok = true;
  switch (item->column()) {
    case kName: l.name = text.toStdString(); break;
    case kGrains: {
      const int n = text.toInt(&ok);
      if (!ok || n < 0) {
        message_->setText(QString("Refused: fill.layers[%1].grain_count must be a whole number >= 0, got \"%2\"").arg(r).arg(text));
        message_->setVisible(true);
        refresh();
        return;
      }
      l.grainCount = n;
      break;
    }
    case kHeight: {
      const double h = text.toDouble(&ok);
      if (!ok || !(h >= 0) || !std::isfinite(h)) {
        message_->setText(QString("Refused: fill.layers[%1].height_m must be a number >= 0 (mm here), got \"%2\"").arg(r).arg(text));
        message_->setVisible(true);
        refresh();
        return;
      }
      l.heightM = h * 1e-3;
      break;
    }
    default: return;
  }
  // Deferred: refreshing the table inside its own itemChanged is not safe.
  QMetaObject::invokeMethod(this, [this, s] { apply(s); }, Qt::QueuedConnection);
}

void LayersDock::onCellDoubleClicked(int row, int column) {
  if (column != kColour) return;
  const auto& layers = doc_->scene().fill.layers;
  if (row < 0 || row >= int(layers.size())) return;
  const QColor c = QColorDialog::getColor(toQColor(layers[size_t(row)].colorRgb), this, "Layer colour");
  if (c.isValid()) setLayerColour(row, c);
}

}  // namespace sp::ui
