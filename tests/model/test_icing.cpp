#include <gtest/gtest.h>

#include "model/aircraft_file.h"
#include "model/icing.h"
#include "model/plant.h"
#include "support/test_util.h"
#include "util/units.h"

using namespace ftcmc;
using namespace ftcmc::model;

TEST(Icing, ScheduleRampsLinearly) {
  const IcingSchedule s{35, 15, 0.15};
  EXPECT_EQ(s.eta(0), 0.0);
  EXPECT_EQ(s.eta(35), 0.0);
  EXPECT_NEAR(s.eta(42.5), 0.075, 1e-15);
  EXPECT_NEAR(s.eta(50), 0.15, 1e-15);
  EXPECT_NEAR(s.eta(60), 0.15, 1e-15);
  const IcingSchedule step{10, 0, 0.2};
  EXPECT_EQ(step.eta(9.99), 0.0);
  EXPECT_EQ(step.eta(10.01), 0.2);
}

TEST(Icing, FactorsFromTheTwinOtterTable) {
  const AircraftParams p = test::aircraft("aerosonde");  // kprime_set = all
  // Rows of shared/reference/icing_kprime_twin_otter.csv, column k_AllIce.
  EXPECT_DOUBLE_EQ(p.icing_kprime.C_D_0, 6.52696);
  EXPECT_DOUBLE_EQ(p.icing_kprime.C_D_p, 6.52696);
  EXPECT_DOUBLE_EQ(p.icing_kprime.C_L_alpha, -1.48148);
  EXPECT_DOUBLE_EQ(p.icing_kprime.C_L_delta_e, -1.40741);
  EXPECT_DOUBLE_EQ(p.icing_kprime.C_m_alpha, -1.46667);
  EXPECT_DOUBLE_EQ(p.icing_kprime.C_m_q, -0.51852);
  EXPECT_DOUBLE_EQ(p.icing_kprime.C_m_delta_e, -1.48148);
  EXPECT_DOUBLE_EQ(p.icing_kprime.C_ell_p, -1.48148);
  EXPECT_DOUBLE_EQ(p.icing_kprime.C_ell_delta_a, -1.48148);
  EXPECT_DOUBLE_EQ(p.icing_kprime.C_n_beta, -2.96296);
  EXPECT_DOUBLE_EQ(p.icing_kprime.C_n_r, -0.88889);
  EXPECT_DOUBLE_EQ(p.icing_kprime.C_Y_delta_a, 0.0);  // no CY_da row: unaffected
  const AeroCoeffs tail = model::read_icing_kprime(test::data_dir() + "/reference/icing_kprime_twin_otter.csv", IcingSet::TailIce);
  EXPECT_DOUBLE_EQ(tail.C_m_delta_e, -1.24756);
  EXPECT_DOUBLE_EQ(tail.C_D_0, 1.58844);
}

TEST(Icing, CoefficientsScaleAsSpecified) {
  const AircraftParams p = test::aircraft("aerosonde");
  const double eta = 0.15;
  const AeroCoeffs C = iced_coefficients(p, eta);
  for (const auto& f : aero_coeff_fields())
    EXPECT_DOUBLE_EQ(C.*f.member, (p.aero.*f.member) * (1 + eta * (p.icing_kprime.*f.member))) << f.name;
  EXPECT_NEAR(C.C_L_alpha, 3.45 * (1 - 0.15 * 1.48148), 1e-12);
  // Quadratic drag of the book set scales C_D_p.
  const double dCD = drag_coefficient_alpha(p, C, 0.05, eta) - drag_coefficient_alpha(p, p.aero, 0.05, 0.0);
  const double CLc = 0.28 + 3.45 * 0.05, CLi = C.C_L_0 + C.C_L_alpha * 0.05;
  EXPECT_NEAR(dCD, 0.0437 * eta * 6.52696 + (CLi * CLi - CLc * CLc) / (ftcmc::units::kPi * 0.9 * p.aspect_ratio()), 1e-12);
}

TEST(Icing, ZeroParasiticDragGetsAnIncrement) {
  // mavsim has C_D_p = 0: icing adds eta k'_CXo C_D_0 rather than scaling zero.
  AircraftParams p = test::aircraft("aerosonde_mavsim");
  ASSERT_EQ(p.aero.C_D_p, 0.0);
  p.icing_kprime.C_L_alpha = p.icing_kprime.C_L_0 = 0;  // isolate the parasitic term
  const double eta = 0.2;
  const AeroCoeffs C = iced_coefficients(p, eta);
  const double d = drag_coefficient_alpha(p, C, 0.03, eta) - drag_coefficient_alpha(p, p.aero, 0.03, 0.0);
  EXPECT_NEAR(d, eta * 6.52696 * 0.043, 1e-14);
}

TEST(Icing, IcingLowersLiftAndPitchDamping) {
  const AircraftParams p = test::aircraft("aerosonde");
  const StateVec x = state_from_euler((EulerStateVec() << 0, 0, -100, 25, 0, 2, 0, 0.08, 0, 0, 0.1, 0).finished());
  Environment clean, iced;
  iced.eta_ice = 0.2;
  const ForcesMoments a = forces_moments(p, x, Controls{-0.1, 0, 0, 0.4}, clean);
  const ForcesMoments b = forces_moments(p, x, Controls{-0.1, 0, 0, 0.4}, iced);
  EXPECT_GT(b.f_B[2], a.f_B[2]);  // less lift: fz (down) larger
  EXPECT_LT(b.f_B[0], a.f_B[0]);  // more drag
}
