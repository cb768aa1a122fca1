// The figures of the current encode as a two-column table (quantity, value).
#pragma once

#include "session/session_types.h"

#include <QAbstractTableModel>

#include <vector>

namespace relume::ui {

class StatsModel : public QAbstractTableModel {
    Q_OBJECT
public:
    explicit StatsModel(QObject* parent = nullptr);

    void setData(const DataInfo& info, const SnapshotPtr& snapshot);
    void clear();

    int rowCount(const QModelIndex& parent = {}) const override;
    int columnCount(const QModelIndex& parent = {}) const override;
    QVariant data(const QModelIndex& index, int role = Qt::DisplayRole) const override;
    QVariant headerData(int section, Qt::Orientation o, int role) const override;

    // The value of the row named `name` (for tests and the report), or an empty string.
    QString value(const QString& name) const;

private:
    struct Row {
        QString name, value, tip;
        bool header = false;
    };
    std::vector<Row> rows_;
};

} // namespace relume::ui
