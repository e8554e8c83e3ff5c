#pragma once

// The JSON of a controller's online adaptation (api/openapi.yaml:
// Adaptation, AdaptationReport): the "adaptation" object of controller and
// experiment requests, and the "adaptation" report of a step's answer.
// Used by api/controller_codec.cc; strict like every codec of the layer.

#include <nlohmann/json.hpp>

#include "api/controller_model.h"
#include "api/json_reader.h"

namespace drc::api {

/// Decodes {"mode", "window", "radius": {...}, "refresh": {...}}; unknown
/// fields, out-of-range numbers and unknown names fail at their pointer
/// ("/adaptation/radius/alpha", ...). Cross-field rules (ceiling >= floor,
/// min_window <= window) are checked too.
void DecodeAdaptation(const json_reader::Reader& reader, AdaptationSpec* adaptation);
/// Every field, defaults included.
nlohmann::json EncodeAdaptation(const AdaptationSpec& adaptation);

/// Decodes a step's adaptation report.
void DecodeAdaptationReport(const json_reader::Reader& reader, AdaptationReportModel* report);
/// Every field.
nlohmann::json EncodeAdaptationReport(const AdaptationReportModel& report);

}  // namespace drc::api
