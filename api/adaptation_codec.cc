#include "api/adaptation_codec.h"

#include <string>

namespace drc::api {
namespace {

using json_reader::IntegerRange;
using json_reader::Reader;

constexpr int kMaxWindow = 2000;

void DecodeRadius(const Reader& reader, OnlineRadiusSpec* radius) {
  if (!reader.StrictObject({"concentration", "alpha", "resamples", "floor", "ceiling", "model_samples"})) return;
  reader.Field("concentration").ReadEnum(&radius->concentration, {"lemma1", "bootstrap"});
  reader.Field("alpha").ReadNumber(&radius->alpha, json_reader::kOpenUnitInterval);
  reader.Field("resamples").ReadInteger(&radius->resamples, IntegerRange{1, 10000});
  reader.Field("floor").ReadNumber(&radius->floor, json_reader::kNonNegative);
  Reader ceiling = reader.Field("ceiling");
  ceiling.ReadNumber(&radius->ceiling, json_reader::kNonNegative);
  if (reader.failed()) return;
  // Checked at the ceiling even when only the floor was given: the pair is
  // what is wrong, and the ceiling is the bound that gives way.
  if (radius->ceiling < radius->floor) {
    (reader.Has("ceiling") ? ceiling : reader.Field("floor"))
        .Fail(reader.Has("ceiling") ? "must be at least the floor" : "must be at most the ceiling");
  }
  reader.Field("model_samples").ReadInteger(&radius->model_samples, IntegerRange{2, 1000});
}

void DecodeRefresh(const Reader& reader, ScenarioRefreshSpec* refresh) {
  if (!reader.StrictObject({"min_window"})) return;
  reader.Field("min_window").ReadInteger(&refresh->min_window, IntegerRange{1, kMaxWindow});
}

}  // namespace

void DecodeAdaptation(const Reader& reader, AdaptationSpec* adaptation) {
  if (!reader.StrictObject({"mode", "window", "radius", "refresh"})) return;
  reader.Field("mode").ReadEnum(&adaptation->mode, {"off", "auto", "radius", "refresh", "radius_and_refresh"});
  reader.Field("window").ReadInteger(&adaptation->window, IntegerRange{2, kMaxWindow});
  reader.Field("radius").Decode(&adaptation->radius, DecodeRadius);
  Reader refresh = reader.Field("refresh");
  refresh.Decode(&adaptation->refresh, DecodeRefresh);
  if (reader.failed() || adaptation->refresh.min_window <= adaptation->window) return;
  if (refresh.Has("min_window")) {
    refresh.Field("min_window").Fail("must be at most the window (" + std::to_string(adaptation->window) + ")");
  } else {
    reader.Field("window").Fail("must be at least refresh.min_window (" +
                                std::to_string(adaptation->refresh.min_window) + ")");
  }
}

nlohmann::json EncodeAdaptation(const AdaptationSpec& adaptation) {
  const OnlineRadiusSpec& radius = adaptation.radius;
  return nlohmann::json::object(
      {{"mode", adaptation.mode},
       {"window", adaptation.window},
       {"radius", nlohmann::json::object({{"concentration", radius.concentration},
                                          {"alpha", radius.alpha},
                                          {"resamples", radius.resamples},
                                          {"floor", radius.floor},
                                          {"ceiling", radius.ceiling},
                                          {"model_samples", radius.model_samples}})},
       {"refresh", nlohmann::json::object({{"min_window", adaptation.refresh.min_window}})}});
}

void DecodeAdaptationReport(const Reader& reader, AdaptationReportModel* report) {
  if (!reader.StrictObject({"radius", "shift", "concentration", "scenario_source", "window"})) return;
  reader.Required("radius").ReadNumbers(&report->radius, json_reader::kAnySize, json_reader::kNonNegative);
  reader.Required("shift").ReadNumber(&report->shift, json_reader::kNonNegative);
  reader.Required("concentration").ReadNumber(&report->concentration, json_reader::kNonNegative);
  reader.Required("scenario_source").ReadEnum(&report->scenario_source, {"model", "mixed", "residuals"});
  reader.Required("window").ReadInteger(&report->window, json_reader::kNonNegativeInteger);
}

nlohmann::json EncodeAdaptationReport(const AdaptationReportModel& report) {
  return nlohmann::json::object({{"radius", report.radius},
                                 {"shift", report.shift},
                                 {"concentration", report.concentration},
                                 {"scenario_source", report.scenario_source},
                                 {"window", report.window}});
}

}  // namespace drc::api
