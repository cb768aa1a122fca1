// Text and JSON reports of an encode or an evaluation, and of a bundle's header.
#pragma once

#include "relume/bundle.h"
#include "relume/dataset.h"
#include "relume/encoder.h"

#include <string>

namespace relume::cli {

struct Report {
    const DataSet* data = nullptr;
    const Model* model = nullptr;
    const EncodeStats* stats = nullptr;
    const BundleInfo* info = nullptr; // eval only
    std::string bundlePath;
    EncodeSettings settings;
};

std::string reportText(const Report& r);
std::string reportJson(const Report& r);
std::string infoText(const BundleInfo& info, const std::string& path);
std::string infoJson(const BundleInfo& info, const std::string& path);

} // namespace relume::cli
