#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross()

namespace granary::dem {
using Vec3 = Eigen::Vector3d;
}
