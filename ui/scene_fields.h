#pragma once
// Widgets bound to single numbers / choices of the scene: an edit builds a
// candidate scene with that one value changed and asks the document to take
// it. A refused value changes nothing: the field turns red and the message
// label names the key and the problem; leaving the field puts the scene's
// value back.
#include <QObject>
#include <QString>
#include <QStringList>
#include <string_view>
#include <functional>
#include <vector>

#include "io/scene_enums.h"
#include "solver/scene.h"

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QWidget;

namespace sp::ui {

class SceneDocument;

/// A name from the scene format's tables (UTF-8 string views) as a QString.
inline QString qstr(std::string_view s) { return QString::fromUtf8(s.data(), qsizetype(s.size())); }

class SceneFields : public QObject {
  Q_OBJECT
 public:
  using Get = std::function<double(const Scene&)>;
  using Set = std::function<void(Scene&, double)>;

  SceneFields(SceneDocument* doc, QLabel* message, QObject* parent = nullptr);

  /// A spin box showing the SI value times `scale` with `suffix` (the unit).
  QDoubleSpinBox* addDouble(const QString& name, double min, double max, int decimals, double scale, const QString& suffix,
                            Get get, Set set, const QString& tip = {});
  QComboBox* addChoice(const QString& name, const QStringList& items, Get get, Set set, const QString& tip = {});
  /// A choice among the names of a scene enumeration (io/scene_enums.h),
  /// offered in the table's order and mapped by value both ways.
  template <class E>
  QComboBox* addEnum(const QString& name, const io::EnumTable<E>& table, std::function<E(const Scene&)> get,
                     std::function<void(Scene&, E)> set, const QString& tip = {}) {
    QStringList items;
    for (const auto& entry : table) items << qstr(entry.first);
    return addChoice(
        name, items, [&table, get](const Scene& s) { return double(io::enumIndex(table, get(s))); },
        [&table, set](Scene& s, double index) {
          const int i = int(index);
          if (i >= 0 && i < int(table.size())) set(s, table[size_t(i)].second);
        },
        tip);
  }
  QCheckBox* addBool(const QString& name, const QString& text, Get get, Set set, const QString& tip = {});

  /// Puts the scene's values into every field that is not holding a refused edit.
  void refresh();
  /// The last refusal (empty after an accepted edit).
  const QString& lastError() const { return lastError_; }

 signals:
  void refused(const QString& message);
  void accepted();

 private:
  struct Field {
    QWidget* widget;
    double scale;
    Get get;
    Set set;
    bool refused = false;
  };
  void apply(size_t index, double displayValue);
  void revert(size_t index);
  void showRefused(size_t index, const QString& message);

  SceneDocument* doc_;
  QLabel* message_;
  std::vector<Field> fields_;
  QString lastError_;
};

}  // namespace sp::ui
