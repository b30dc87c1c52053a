#include "model/icing.h"

#include <utility>

namespace ftcmc::model {

std::vector<double AeroCoeffs::*> icing_targets(std::string_view n, bool* known) {
  using A = AeroCoeffs;
  static const std::pair<std::string_view, std::vector<double A::*>> table[] = {
      {"CXo", {&A::C_D_0, &A::C_D_p}},  {"CX_a", {&A::C_D_alpha}},     {"CX_a2", {}},
      {"CZo", {&A::C_L_0}},             {"CZ_a", {&A::C_L_alpha}},     {"CZ_q", {&A::C_L_q}},
      {"CZ_de", {&A::C_L_delta_e}},     {"Cmo", {&A::C_m_0}},          {"Cm_a", {&A::C_m_alpha}},
      {"Cm_q", {&A::C_m_q}},            {"Cm_de", {&A::C_m_delta_e}},  {"CY_beta", {&A::C_Y_beta}},
      {"CY_p", {&A::C_Y_p}},            {"CY_r", {&A::C_Y_r}},         {"CY_da", {&A::C_Y_delta_a}},
      {"CY_dr", {&A::C_Y_delta_r}},     {"Cl_beta", {&A::C_ell_beta}}, {"Cl_p", {&A::C_ell_p}},
      {"Cl_r", {&A::C_ell_r}},          {"Cl_da", {&A::C_ell_delta_a}}, {"Cl_dr", {&A::C_ell_delta_r}},
      {"Cn_beta", {&A::C_n_beta}},      {"Cn_p", {&A::C_n_p}},         {"Cn_r", {&A::C_n_r}},
      {"Cn_da", {&A::C_n_delta_a}},     {"Cn_dr", {&A::C_n_delta_r}},
  };
  for (const auto& [name, targets] : table)
    if (name == n) {
      *known = true;
      return targets;
    }
  *known = false;
  return {};
}

}  // namespace ftcmc::model
