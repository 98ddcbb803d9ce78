#pragma once
#include <Eigen/Core>

namespace granary::dem {
using Vec3 = Eigen::Vector3d;
}
