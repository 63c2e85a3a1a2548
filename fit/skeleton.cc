#include "fit/skeleton.h"

namespace keyfit {

std::string Skeleton::RotationOrder(const Joint& joint) {
  std::string order;
  for (Dof d : joint.channels) {
    if (d == Dof::kXRotation) order += 'X';
    if (d == Dof::kYRotation) order += 'Y';
    if (d == Dof::kZRotation) order += 'Z';
  }
  return order;
}

}  // namespace keyfit
