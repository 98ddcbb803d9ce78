#pragma once
// One coarse species, 2 % of the thesis fill (about 1 300 grains) in the full-size rig: seconds of
// wall time, long enough to interrupt (at 0.5 % the job is over in half a second, before it can be
// killed).

namespace granary::testing {

inline constexpr const char* kTinyStudy = R"({
  "format_version": 1,
  "name": "tiny",
  "particles": {"fill_mass_kg": 2.28},
  "run": {"scale": 0.02, "scale_geometry": false, "max_fill_time_s": 0.3, "max_settle_time_s": 0.2,
          "max_discharge_time_s": 1.5, "jam_time_s": 0.3, "seed": 7, "replicates": 1, "threads": 2}
})";

}  // namespace granary::testing
