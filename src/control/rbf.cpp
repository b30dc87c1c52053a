#include "control/rbf.h"

namespace ftcmc::control {

int RbfParams::features() const {
  const int grid = input == RbfInput::Command ? centres : centres * centres;
  return grid + (constant_unit ? 1 : 0);
}

}  // namespace ftcmc::control
