#include "model/aircraft.h"

namespace ftcmc::model {

const std::array<AeroCoeffField, 31>& aero_coeff_fields() {
#define FTCMC_F(n) AeroCoeffField{#n, &AeroCoeffs::n}
  static const std::array<AeroCoeffField, 31> fields = {
      FTCMC_F(C_L_0),      FTCMC_F(C_L_alpha),   FTCMC_F(C_L_q),        FTCMC_F(C_L_delta_e),
      FTCMC_F(C_D_0),      FTCMC_F(C_D_alpha),   FTCMC_F(C_D_q),        FTCMC_F(C_D_delta_e),
      FTCMC_F(C_D_p),      FTCMC_F(C_m_0),       FTCMC_F(C_m_alpha),    FTCMC_F(C_m_q),
      FTCMC_F(C_m_delta_e), FTCMC_F(C_Y_0),      FTCMC_F(C_Y_beta),     FTCMC_F(C_Y_p),
      FTCMC_F(C_Y_r),      FTCMC_F(C_Y_delta_a), FTCMC_F(C_Y_delta_r),  FTCMC_F(C_ell_0),
      FTCMC_F(C_ell_beta), FTCMC_F(C_ell_p),     FTCMC_F(C_ell_r),      FTCMC_F(C_ell_delta_a),
      FTCMC_F(C_ell_delta_r), FTCMC_F(C_n_0),    FTCMC_F(C_n_beta),     FTCMC_F(C_n_p),
      FTCMC_F(C_n_r),      FTCMC_F(C_n_delta_a), FTCMC_F(C_n_delta_r)};
#undef FTCMC_F
  return fields;
}

InertiaGammas inertia_gammas(const AircraftParams& p) {
  InertiaGammas G{};
  const double Jx = p.Jx, Jy = p.Jy, Jz = p.Jz, Jxz = p.Jxz;
  const double Gam = Jx * Jz - Jxz * Jxz;
  G.g[0] = Gam;
  G.g[1] = Jxz * (Jx - Jy + Jz) / Gam;
  G.g[2] = (Jz * (Jz - Jy) + Jxz * Jxz) / Gam;
  G.g[3] = Jz / Gam;
  G.g[4] = Jxz / Gam;
  G.g[5] = (Jz - Jx) / Jy;
  G.g[6] = Jxz / Jy;
  G.g[7] = ((Jx - Jy) * Jx + Jxz * Jxz) / Gam;
  G.g[8] = Jx / Gam;
  return G;
}

}  // namespace ftcmc::model
