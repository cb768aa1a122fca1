#include "support/test_support.h"

#include "util/app_settings.h"

#include "session/snapshot_builder.h"

#include "relume/sample_scene.h"

#include <QCoreApplication>
#include <QElapsedTimer>

namespace relume::ui::test {

std::shared_ptr<const relume::DataSet> tinyData(int width, int height, int thetas, int phis) {
    relume::SampleSceneOptions o;
    o.width = width;
    o.height = height;
    o.thetaCount = thetas;
    o.phiCount = phis;
    return std::make_shared<const relume::DataSet>(relume::makeSampleDataSet(o));
}

relume::EncodeSettings quickSettings(int k) {
    relume::EncodeSettings s;
    s.k = k;
    s.threads = 2;
    return s;
}

relume::EncodeSettings paperSettings(int k) {
    relume::EncodeSettings s = quickSettings(k);
    s.profile = relume::Profile::Paper;
    return s;
}

SnapshotPtr encodeSnapshot(const relume::DataSet& data, const relume::EncodeSettings& settings) {
    QElapsedTimer t;
    t.start();
    auto r = relume::encodeDataSet(data, settings);
    if (!r)
        return nullptr;
    return buildSnapshot(std::move(r.value()), settings, 1, double(t.nsecsElapsed()) * 1e-9);
}

void setTestApplicationNames() {
    QCoreApplication::setOrganizationName(QStringLiteral("RelumeTests"));
    QCoreApplication::setApplicationName(QStringLiteral("relume-ui-tests"));
    AppSettings::useScratchScope();
}

} // namespace relume::ui::test
