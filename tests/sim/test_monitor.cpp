// The per-criterion margins: 1 at the trim, 0 at the limit, <= 0 exactly when the criterion trips,
// continuous in the state; safety_margin their minimum, and <= 0 for every failure.
#include <gtest/gtest.h>

#include <cmath>
#include <utility>

#include "sim/monitor.h"
#include "util/units.h"

using namespace ftcmc::sim;

namespace {
constexpr double kRadPerDeg = ftcmc::units::kRadPerDeg;
const TrimPoint kTrim{25.0, 0.08, 0.0, 0.08, 100.0};

StepSample at_trim(double t) {
  StepSample s;
  s.t = t;
  s.Phi = {0, 0.08, 0};
  s.Phi_d = s.Phi;
  s.Va = kTrim.Va;
  s.alpha = kTrim.alpha;
  s.h = kTrim.h;
  s.delta_unsat.setZero();
  s.delta_limit.setConstant(0.4);
  s.fa_true.setZero(), s.fa_est.setZero(), s.fs_true.setZero(), s.fs_est.setZero();
  return s;
}
}  // namespace

TEST(Monitor, EveryMarginIsOneAtTheTrim) {
  Monitor m(FailureCriteria{}, 1.0, kTrim);
  for (int k = 0; k < 10; ++k) EXPECT_TRUE(m.observe(at_trim(0.1 * k)));
  const auto r = m.finish();
  for (int i = 0; i < kCriterionCount; ++i) EXPECT_NEAR(r.margins[static_cast<std::size_t>(i)], 1.0, 1e-12) << criterion_name(static_cast<Criterion>(i));
  EXPECT_NEAR(r.safety_margin, 1.0, 1e-12);
}

TEST(Monitor, EachMarginReachesZeroAtItsLimitAndTripsThere) {
  // Walk one quantity towards its limit: the margin falls linearly to 0 at the limit, and the run
  // trips exactly when it is <= 0, with that criterion's status.
  const FailureCriteria c;
  struct Walk {
    Criterion criterion;
    RunStatus status;
    void (*set)(StepSample&, double x);  // x = 0 at the trim, 1 at the limit
  };
  const Walk walks[] = {
      {Criterion::Attitude, RunStatus::LossOfControl, [](StepSample& s, double x) { s.Phi[0] = x * FailureCriteria{}.attitude_error_rad; }},
      {Criterion::Heading, RunStatus::LossOfControl, [](StepSample& s, double x) { s.Phi[2] = x * FailureCriteria{}.heading_error_rad; }},
      {Criterion::Alpha, RunStatus::Stall, [](StepSample& s, double x) { s.alpha = kTrim.alpha + x * (FailureCriteria{}.alpha_max_rad - kTrim.alpha); }},
      {Criterion::AirspeedLow, RunStatus::Envelope, [](StepSample& s, double x) { s.Va = kTrim.Va - x * (kTrim.Va - FailureCriteria{}.airspeed_min); }},
      {Criterion::AirspeedHigh, RunStatus::Envelope, [](StepSample& s, double x) { s.Va = kTrim.Va + x * (FailureCriteria{}.airspeed_max - kTrim.Va); }},
      {Criterion::Altitude, RunStatus::Envelope, [](StepSample& s, double x) { s.h = kTrim.h - x * FailureCriteria{}.altitude_loss_m; }},
      // Bank against the commanded bank: a commanded 20 deg turn tracked exactly keeps margin 1.
      {Criterion::Bank, RunStatus::Envelope, [](StepSample& s, double x) {
         s.Phi_d[0] = 20 * kRadPerDeg;
         s.Phi[0] = 20 * kRadPerDeg + x * (FailureCriteria{}.bank_rad - 20 * kRadPerDeg);
         s.Phi_d[0] = s.Phi[0] - std::min(s.Phi[0] - 20 * kRadPerDeg, 0.5 * FailureCriteria{}.attitude_error_rad);  // keep the attitude error inside
       }},
  };
  for (const Walk& w : walks) {
    for (double x : {0.25, 0.5, 0.999}) {
      Monitor m(c, 1.0, kTrim);
      StepSample s = at_trim(2.0);
      w.set(s, x);
      EXPECT_TRUE(m.observe(s)) << criterion_name(w.criterion) << " " << x;
      const double got = m.finish().margins[static_cast<std::size_t>(w.criterion)];
      if (w.criterion != Criterion::Bank) {
        EXPECT_NEAR(got, 1 - x, 1e-9) << criterion_name(w.criterion);
      }
      EXPECT_GT(got, 0.0) << criterion_name(w.criterion);
    }
    Monitor m(c, 1.0, kTrim);
    StepSample s = at_trim(2.0);
    w.set(s, 1.001);
    EXPECT_FALSE(m.observe(s)) << criterion_name(w.criterion);
    EXPECT_EQ(m.status(), w.status) << criterion_name(w.criterion);
    const auto r = m.finish();
    EXPECT_LE(r.margins[static_cast<std::size_t>(w.criterion)], 0.0) << criterion_name(w.criterion);
    EXPECT_LE(r.safety_margin, 0.0);
  }
}

TEST(Monitor, TheCommandedTurnIsNotALossOfBankMargin) {
  Monitor m(FailureCriteria{}, 1.0, kTrim);
  StepSample s = at_trim(2.0);
  s.Phi[0] = s.Phi_d[0] = 20 * kRadPerDeg;  // tracked exactly
  EXPECT_TRUE(m.observe(s));
  EXPECT_NEAR(m.finish().margins[static_cast<std::size_t>(Criterion::Bank)], 1.0, 1e-12);
}

TEST(Monitor, FailuresWithoutATrippedCriterionHaveNoMarginLeft) {
  Monitor m(FailureCriteria{}, 1.0, kTrim);
  EXPECT_TRUE(m.observe(at_trim(2.0)));
  m.mark(RunStatus::Timeout, 2.0, "wall time");
  const auto r = m.finish();
  EXPECT_LE(r.safety_margin, 0.0);
  EXPECT_NEAR(r.margins[0], 1.0, 1e-12);  // no criterion tripped
}

// A law that makes no estimate (NaN) has no estimation error, also in a run that ends before the
// first fault onset, where no sample enters the sums; a law that makes one gets an RMS (0 here).
TEST(Monitor, NoEstimateIsNaNEvenWithoutASample) {
  for (bool estimates : {false, true}) {
    Monitor m(FailureCriteria{}, 10.0, kTrim);
    for (int k = 0; k < 5; ++k) {
      StepSample s = at_trim(0.1 * k);
      if (!estimates) s.fa_est.setConstant(std::nan("")), s.fs_est.setConstant(std::nan(""));
      EXPECT_TRUE(m.observe(s));
    }
    const auto r = m.finish();
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(std::isnan(r.actuator_est_rms[i]), !estimates) << i;
      EXPECT_EQ(std::isnan(r.gyro_est_rms[i]), !estimates) << i;
    }
  }
}

TEST(Monitor, TheReasonNamesTheCriterionTheAxisAndTheTime) {
  // Each criterion tripped alone: the reason says which one, on which axis, against what limit, when.
  struct Case {
    void (*set)(StepSample&);
    const char* reason;
  };
  const Case cases[] = {
      {[](StepSample& s) { s.Phi[0] = 10.3 * kRadPerDeg; }, "roll error 10.3 deg > 10 deg at 25.47 s"},
      {[](StepSample& s) { s.Phi[1] = 0.08 - 10.6 * kRadPerDeg; }, "pitch error 10.6 deg > 10 deg at 25.47 s"},
      {[](StepSample& s) { s.Phi[2] = -31 * kRadPerDeg; }, "heading error 31.0 deg > 30 deg at 25.47 s"},
      {[](StepSample& s) { s.alpha = 16.5 * kRadPerDeg; }, "alpha 16.5 deg > 16 deg (stall) at 25.47 s"},
      {[](StepSample& s) { s.Va = 14.5; }, "airspeed 14.5 m/s < 15 m/s at 25.47 s"},
      {[](StepSample& s) { s.Va = 41; }, "airspeed 41.0 m/s > 40 m/s at 25.47 s"},
      {[](StepSample& s) { s.h = 40; }, "altitude loss 60.0 m > 50 m at 25.47 s"},
  };
  FailureCriteria c;
  c.attitude_error_rad = 10 * kRadPerDeg;
  for (const auto& k : cases) {
    Monitor m(c, 1.0, kTrim);
    StepSample s = at_trim(25.47);
    k.set(s);
    EXPECT_FALSE(m.observe(s)) << k.reason;
    EXPECT_EQ(m.reason(), k.reason);
    EXPECT_DOUBLE_EQ(m.t_fail(), 25.47);
  }
}

// Flying on past a failure: the first failure stays the one recorded; time outside counts the steps
// with a criterion tripped; recovered needs the last recovery_hold_s inside, and is NaN where the run
// did not fail, stopped at it, or ended early.
TEST(Monitor, FlyingOnRecordsTheFirstFailureTheTimeOutsideAndTheRecovery) {
  FailureCriteria c;
  c.recovery_hold_s = 5;
  auto fly = [&](double out_from, double out_to, double bank_deg, double end, bool reached_end, bool flew_on = true) {
    Monitor m(c, 0.0, kTrim);
    for (int k = 0; k * 0.01 <= end + 1e-9; ++k) {
      StepSample s = at_trim(k * 0.01);
      if (s.t >= out_from - 1e-9 && s.t < out_to - 1e-9) s.Phi[0] = bank_deg * kRadPerDeg;  // past the 15 deg attitude error
      m.observe(s);
    }
    return std::make_pair(m.finish(reached_end, flew_on), m);
  };
  // Out of the attitude criterion over [2, 3) s (100 steps), then inside to 10 s: recovered.
  auto [r, m] = fly(2, 3, 20, 10, true);
  EXPECT_EQ(m.status(), RunStatus::LossOfControl);
  EXPECT_DOUBLE_EQ(m.t_fail(), 2.0);
  EXPECT_EQ(m.reason(), "roll error 20.0 deg > 15 deg at 2.00 s");
  EXPECT_EQ(r.recovered, 1.0);
  EXPECT_NEAR(r.time_outside_s, 1.0, 1e-9);
  EXPECT_LE(r.safety_margin, 0.0);
  // A second, later excursion does not replace the first failure, and back inside only 4 s before
  // the end is not recovered (hold 5 s).
  Monitor m2(c, 0.0, kTrim);
  for (int k = 0; k * 0.01 <= 10 + 1e-9; ++k) {
    StepSample s = at_trim(k * 0.01);
    if ((s.t >= 2 && s.t < 3) || (s.t >= 5.5 && s.t < 6)) s.Phi[0] = (s.t < 4 ? 20 : 30) * kRadPerDeg;
    m2.observe(s);
  }
  const auto r2 = m2.finish(true);
  EXPECT_EQ(m2.reason(), "roll error 20.0 deg > 15 deg at 2.00 s");
  EXPECT_EQ(r2.recovered, 0.0);
  EXPECT_NEAR(r2.time_outside_s, 1.5, 1e-9);
  // Outside until the end: not recovered.
  EXPECT_EQ(fly(2, 11, 20, 10, true).first.recovered, 0.0);
  // Never out: recovered NaN (nothing to recover from), time outside 0.
  const auto ok = fly(20, 21, 20, 10, true).first;
  EXPECT_TRUE(std::isnan(ok.recovered));
  EXPECT_EQ(ok.time_outside_s, 0.0);
  // Stopped at the failure (even one at its last step), or ended early: both NaN.
  const auto stopped = fly(2, 3, 20, 2, true, /*flew_on=*/false).first;
  EXPECT_TRUE(std::isnan(stopped.recovered));
  EXPECT_TRUE(std::isnan(stopped.time_outside_s));
  // Flown on, the first failure at the last step: not recovered, one step outside.
  const auto last = fly(10, 11, 20, 10, true).first;
  EXPECT_EQ(last.recovered, 0.0);
  EXPECT_NEAR(last.time_outside_s, 0.01, 1e-12);
  const auto early = fly(2, 3, 20, 10, false).first;
  EXPECT_TRUE(std::isnan(early.recovered));
  EXPECT_TRUE(std::isnan(early.time_outside_s));
}
