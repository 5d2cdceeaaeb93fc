#include "ui/scene_fields.h"

#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QLabel>
#include <cmath>

#include "ui/scene_document.h"

namespace sp::ui {

SceneFields::SceneFields(SceneDocument* doc, QLabel* message, QObject* parent)
    : QObject(parent), doc_(doc), message_(message) {
  connect(doc_, &SceneDocument::changed, this, &SceneFields::refresh);
}

QDoubleSpinBox* SceneFields::addDouble(const QString& name, double min, double max, int decimals, double scale,
                                       const QString& suffix, Get get, Set set, const QString& tip) {
  auto* box = new QDoubleSpinBox;
  box->setObjectName(name);
  box->setDecimals(decimals);
  box->setRange(min, max);
  box->setSuffix(suffix.isEmpty() ? QString() : " " + suffix);
  box->setKeyboardTracking(true);  // the preview follows every keystroke
  box->setAccelerated(true);
  box->setSingleStep(std::pow(10.0, -std::min(decimals, 2)));
  if (!tip.isEmpty()) box->setToolTip(tip);
  const size_t index = fields_.size();
  fields_.push_back({box, scale, std::move(get), std::move(set)});
  box->setValue(fields_.back().get(doc_->scene()) * scale);
  connect(box, &QDoubleSpinBox::valueChanged, this, [this, index](double v) { apply(index, v); });
  connect(box, &QDoubleSpinBox::editingFinished, this, [this, index] { revert(index); });
  return box;
}

QComboBox* SceneFields::addChoice(const QString& name, const QStringList& items, Get get, Set set, const QString& tip) {
  auto* box = new QComboBox;
  box->setObjectName(name);
  box->addItems(items);
  if (!tip.isEmpty()) box->setToolTip(tip);
  const size_t index = fields_.size();
  fields_.push_back({box, 1.0, std::move(get), std::move(set)});
  box->setCurrentIndex(int(fields_.back().get(doc_->scene())));
  connect(box, &QComboBox::currentIndexChanged, this, [this, index](int i) {
    apply(index, double(i));
    revert(index);
  });
  return box;
}

QCheckBox* SceneFields::addBool(const QString& name, const QString& text, Get get, Set set, const QString& tip) {
  auto* box = new QCheckBox(text);
  box->setObjectName(name);
  if (!tip.isEmpty()) box->setToolTip(tip);
  const size_t index = fields_.size();
  fields_.push_back({box, 1.0, std::move(get), std::move(set)});
  box->setChecked(fields_.back().get(doc_->scene()) != 0);
  connect(box, &QCheckBox::toggled, this, [this, index](bool on) {
    apply(index, on ? 1.0 : 0.0);
    revert(index);
  });
  return box;
}

void SceneFields::apply(size_t index, double displayValue) {
  Field& f = fields_[index];
  Scene candidate = doc_->scene();
  f.set(candidate, displayValue / f.scale);
  const std::vector<io::SceneIssue> issues = doc_->trySet(candidate);
  if (!issues.empty()) {
    showRefused(index, QString::fromStdString(io::formatIssues(issues)).trimmed());
    return;
  }
  f.refused = false;
  f.widget->setStyleSheet({});
  lastError_.clear();
  if (message_) {
    message_->setText({});
    message_->setVisible(false);
  }
  emit accepted();
}

void SceneFields::showRefused(size_t index, const QString& message) {
  Field& f = fields_[index];
  f.refused = true;
  f.widget->setStyleSheet("background-color: #f6c6c6;");
  lastError_ = "Refused, the scene is unchanged: " + message;
  if (message_) {
    message_->setText(lastError_);
    message_->setVisible(true);
  }
  emit refused(lastError_);
}

void SceneFields::revert(size_t index) {
  Field& f = fields_[index];
  if (!f.refused) return;
  f.refused = false;
  f.widget->setStyleSheet({});
  const double v = f.get(doc_->scene()) * f.scale;
  f.widget->blockSignals(true);
  if (auto* d = qobject_cast<QDoubleSpinBox*>(f.widget)) d->setValue(v);
  else if (auto* c = qobject_cast<QComboBox*>(f.widget)) c->setCurrentIndex(int(v));
  else if (auto* b = qobject_cast<QCheckBox*>(f.widget)) b->setChecked(v != 0);
  f.widget->blockSignals(false);
}

void SceneFields::refresh() {
  for (Field& f : fields_) {
    if (f.refused) continue;
    const double v = f.get(doc_->scene()) * f.scale;
    f.widget->blockSignals(true);
    if (auto* d = qobject_cast<QDoubleSpinBox*>(f.widget)) {
      if (std::abs(d->value() - v) > 0.5 * std::pow(10.0, -d->decimals())) d->setValue(v);
    } else if (auto* c = qobject_cast<QComboBox*>(f.widget)) {
      c->setCurrentIndex(int(v));
    } else if (auto* b = qobject_cast<QCheckBox*>(f.widget)) {
      b->setChecked(v != 0);
    }
    f.widget->blockSignals(false);
  }
}

}  // namespace sp::ui
