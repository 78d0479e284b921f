#pragma once
// `scanforge scan`: runs the whole pipeline on one source and writes mesh, trajectory, report.
#include <cstddef>
#include <string>

namespace sf::fw {

struct ScanOptions {
  std::string source;        // empty = the built-in synthetic scene
  std::size_t frames = 0;    // 0 = all
  std::string intrinsics;    // "fx,fy,cx,cy" override, at the source resolution
  double depth_scale = 0.0;  // raw units per metre; 0 = the source's default
  std::string config_path;   // TOML; empty = defaults
  std::string mesh_path = "scan.ply";
  std::string trajectory_path;   // empty = not written
  std::string stats_path;        // empty = not written
  bool realtime = false;         // pace a file source at 30 Hz and drop frames like a live sensor
  bool quiet = false;            // no progress line (it shows only when stderr is a terminal)
  bool skip_bad_frames = false;  // a replay drops and counts a corrupt frame, as a live sensor does
};

// Returns the process exit code: 0 on success, 1 on any error (one line on stderr).
int run_scan(const ScanOptions& options);

}  // namespace sf::fw
