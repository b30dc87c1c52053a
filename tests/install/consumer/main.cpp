// Trims the installed aerosonde through the installed library; prints the throttle.
#include <cstdio>

#include "model/aircraft_file.h"
#include "trim/trim.h"

int main(int argc, char** argv) {
  if (argc < 2) return 2;
  const auto p = ftcmc::model::load_aircraft(argv[1]);
  const auto t = ftcmc::trim::trim(p, ftcmc::trim::TrimRequest{});
  std::printf("%.6f %.3e\n", t.controls.delta_t, t.residual);
  return t.residual < 1e-8 ? 0 : 1;
}
