#include "app/scenario_report.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <sstream>

#include "app/output.h"
#include "robot/file_io.h"

namespace omnimerge::app {
namespace {

std::string Base64(const std::vector<uint8_t>& in) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  for (size_t i = 0; i < in.size(); i += 3) {
    uint32_t v = uint32_t(in[i]) << 16;
    if (i + 1 < in.size()) v |= uint32_t(in[i + 1]) << 8;
    if (i + 2 < in.size()) v |= in[i + 2];
    out += k[(v >> 18) & 63];
    out += k[(v >> 12) & 63];
    out += i + 1 < in.size() ? k[(v >> 6) & 63] : '=';
    out += i + 2 < in.size() ? k[v & 63] : '=';
  }
  return out;
}

std::string Html(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else o += c;
  }
  return o;
}

nlohmann::json EventJson(const JudgedEvent& e) {
  nlohmann::json j = {{"kind", e.kind},          {"time_s", e.time_s},
                      {"reference", e.reference}, {"map", e.map},
                      {"matched_reference", e.matched_reference},
                      {"posterior", e.posterior}, {"correct", e.correct},
                      {"gt_distance_m", e.gt_distance_m},
                      {"where", {e.where_W.x, e.where_W.y}}};
  if (!e.reason.empty()) j["reason"] = e.reason;
  if (e.contradiction >= 0) j["contradiction"] = e.contradiction;
  if (e.kind != "rejected") {
    j["match_error_m"] = e.match_error_m;
    j["match_error_deg"] = e.match_error_deg;
  }
  if (e.kind == "merge") {
    j["transform_error_m"] = e.transform_error_m;
    j["transform_error_deg"] = e.transform_error_deg;
    j["drift_m"] = e.drift_m;
    j["drift_deg"] = e.drift_deg;
  }
  return j;
}

}  // namespace

int RunReport::Count(const std::string& kind, bool correct) const {
  int n = 0;
  for (const JudgedEvent& e : events) n += e.kind == kind && e.correct == correct;
  return n;
}

cv::Mat DrawPosterior(const std::vector<double>& p, const std::string& title) {
  const int w = std::max<int>(400, static_cast<int>(p.size()) * 4 + 80), h = 260;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  const int x0 = 50, y0 = h - 30, plot_h = h - 70;
  cv::line(img, {x0, y0}, {w - 10, y0}, cv::Scalar(0, 0, 0));
  cv::line(img, {x0, y0}, {x0, y0 - plot_h}, cv::Scalar(0, 0, 0));
  const double bw = static_cast<double>(w - x0 - 20) / std::max<size_t>(1, p.size());
  for (size_t i = 0; i < p.size(); ++i) {
    const int bh = static_cast<int>(std::clamp(p[i], 0.0, 1.0) * plot_h);
    const cv::Scalar colour = i == 0 ? cv::Scalar(60, 60, 200) : cv::Scalar(180, 110, 30);
    cv::rectangle(img, cv::Point(x0 + static_cast<int>(i * bw), y0 - bh),
                  cv::Point(x0 + static_cast<int>((i + 1) * bw) - 1, y0), colour, cv::FILLED);
  }
  cv::putText(img, title, {x0, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, "1", {x0 - 20, y0 - plot_h + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0));
  cv::putText(img, "0", {x0 - 20, y0 + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0));
  cv::putText(img, "new place | node index ->", {x0, h - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
              cv::Scalar(0, 0, 0));
  return img;
}

Status WriteRunReport(const RunReport& r, const std::string& dir) {
  OM_RETURN_IF_ERROR(EnsureDirectory(dir));
  nlohmann::json events = nlohmann::json::array();
  for (const JudgedEvent& e : r.events) events.push_back(EventJson(e));
  nlohmann::json fn = nlohmann::json::array();
  for (const Point2& p : r.false_negatives_W) fn.push_back({p.x, p.y});
  const nlohmann::json result = {
      {"version", 1},
      {"scenario", r.scenario},
      {"run", r.run},
      {"seed", r.seed},
      {"loop_closures", r.Count("loop_closure", true) + r.Count("loop_closure", false)},
      {"false_loop_closures", r.Count("loop_closure", false)},
      {"merges", r.Count("merge", true) + r.Count("merge", false)},
      {"false_merges", r.Count("merge", false)},
      {"missed_merges", static_cast<int>(r.reachable_maps_missed.size())},
      {"rejected_matches", r.Count("rejected", true) + r.Count("rejected", false)},
      {"false_negatives", static_cast<int>(r.false_negatives_W.size())},
      {"wall_seconds", r.wall_seconds},
      {"details",
       {{"simulated_seconds", r.simulated_seconds},
        {"revisit_radius_m", r.revisit_radius_m},
        {"references", r.references},
        {"loaded_maps", r.loaded_maps},
        {"missed_maps", r.reachable_maps_missed},
        {"events", events},
        {"false_negative_positions", fn},
        {"map_rms_error_m", r.map_rms_error_m},
        {"acceptance_index", r.acceptance_index},
        {"place_query_ms", r.place_query_ms},
        {"exhaustive_match_ms", r.exhaustive_match_ms},
        {"exhaustive_over_place_ratio",
         r.place_query_ms > 0 ? r.exhaustive_match_ms / r.place_query_ms : 0.0},
        {"problems", r.problems}}}};
  OM_RETURN_IF_ERROR(WriteJsonFile(dir + "/result.json", result));

  std::ostringstream html;
  html << "<!doctype html><html><head><meta charset=\"utf-8\"><title>omnimerge: " << Html(r.scenario)
       << "</title><style>body{font-family:sans-serif;max-width:1100px;margin:2em auto}"
          "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px 8px}"
          "img{max-width:100%;border:1px solid #ddd}</style></head><body>\n";
  html << "<h1>Scenario " << Html(r.scenario) << " &mdash; run " << Html(r.run) << ", seed " << r.seed
       << "</h1>\n<table>";
  for (const char* k : {"loop_closures", "false_loop_closures", "merges", "false_merges",
                        "missed_merges", "rejected_matches", "false_negatives", "wall_seconds"}) {
    html << "<tr><th>" << k << "</th><td>" << result[k].dump() << "</td></tr>";
  }
  html << "<tr><th>map RMS error</th><td>" << r.map_rms_error_m << " m</td></tr>"
       << "<tr><th>acceptance index</th><td>" << r.acceptance_index << "</td></tr>"
       << "<tr><th>place query vs exhaustive PSM</th><td>" << r.place_query_ms << " ms vs "
       << r.exhaustive_match_ms << " ms</td></tr></table>\n";
  auto embed = [&](const cv::Mat& img, const std::string& file, const std::string& caption) -> Status {
    if (img.empty()) return Status::Ok();
    std::vector<uint8_t> png;
    if (!cv::imencode(".png", img, png)) return Internal("cannot encode " + file);
    OM_RETURN_IF_ERROR(WriteFileAtomically(dir + "/" + file, png));
    html << "<figure><img src=\"data:image/png;base64," << Base64(png) << "\"><figcaption>"
         << Html(caption) << "</figcaption></figure>\n";
    return Status::Ok();
  };
  OM_RETURN_IF_ERROR(embed(r.map_picture, "map.png",
                           "Merged map in the world frame (aligned to ground truth). Yellow: correct "
                           "loop closures and merges; magenta: false positives; blue: false "
                           "negatives (true revisits not detected); grey line: ground truth path."));
  for (size_t k = 0; k < r.posterior_pictures.size(); ++k) {
    OM_RETURN_IF_ERROR(embed(r.posterior_pictures[k], "posterior_" + std::to_string(k) + ".png",
                             "Posterior at merge " + std::to_string(k + 1) + " (cf. seed 000 Fig. 5(c))"));
  }
  html << "<h2>Events</h2><table><tr><th>t (s)</th><th>kind</th><th>map</th><th>ref</th><th>matched</th>"
          "<th>posterior</th><th>correct</th><th>GT distance (m)</th><th>note</th></tr>";
  for (const JudgedEvent& e : r.events) {
    html << "<tr><td>" << e.time_s << "</td><td>" << e.kind << "</td><td>" << Html(e.map) << "</td><td>"
         << e.reference << "</td><td>" << e.matched_reference << "</td><td>" << e.posterior
         << "</td><td>" << (e.correct ? "yes" : "no") << "</td><td>" << e.gt_distance_m << "</td><td>"
         << Html(e.reason) << "</td></tr>";
  }
  html << "</table>";
  if (!r.problems.empty()) {
    html << "<h2>Problems</h2><ul>";
    for (const std::string& p : r.problems) html << "<li>" << Html(p) << "</li>";
    html << "</ul>";
  }
  html << "</body></html>\n";
  return WriteFileAtomically(dir + "/report.html", html.str());
}

}  // namespace omnimerge::app
