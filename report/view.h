// sprawl view: one self-contained HTML page that plays a run (three.js inlined, data embedded),
// or a study's result table. docs/viewer.md describes the page, the data and the browser test.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/scenario.h"
#include "core/trajectory.h"

namespace sprawl::view {

// At most this many frames are embedded; a longer trajectory keeps every k-th row,
// k = ceil(rows / kMaxFrames), and always its last row (docs/viewer.md, "Data").
constexpr int kMaxFrames = 6000;

struct RunPage {
  Trajectory trajectory;          // the recorded samples (read_trajectory_csv)
  std::string trajectory_source;  // the CSV's name, shown on the page
  Scenario design;                // the design as run: geometry, incline, duration
  std::string design_source;      // where the design came from, shown on the page
  nlohmann::json summary;         // the run's summary JSON (sprawl simulate --out), or null
  std::string three_js;           // the three.js library's source text, inlined
};

// The embedded data: {meta, geometry, summary, frames: {t, pos, quat, ..., fn, ff, cp}}.
// Every per-frame array has `meta.frames` entries (or that many times the entry width).
nlohmann::ordered_json run_page_data(const RunPage& p);

// The whole page, ready to write to a file.
std::string build_run_page(const RunPage& p);

// The study page: `results` is DIR/results.json (doe/results.h); links[i] is the relative link
// of rows[i]'s run page, or "" when the run kept no trajectory.
std::string build_study_page(const nlohmann::json& results, const std::vector<std::string>& links,
                             const std::string& title);

// The three.js file: $SPRAWL_THREE_JS if set, else the path found at configure time
// (Debian's libjs-three). Throws InputError naming the path when it cannot be read.
std::string three_js_path();
std::string load_three_js();

// Makes JSON or JavaScript text safe inside <script>: "</script" becomes "<\/script" and "<!--"
// "\u003c!--" (the same JSON string, the same JS string literal).
std::string script_safe(const std::string& text);

}  // namespace sprawl::view
