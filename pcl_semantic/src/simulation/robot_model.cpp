#include <pcl_semantic/simulation/robot_model.h>

#include <limits>

namespace pcl_semantic
{
RobotModel
RobotModel::kurt3d()
{
  RobotModel robot;
  robot.sensor_height = 0.50;
  // Kurt3D body, 45 x 33 x 26 cm, 6 cm above the floor (scanner centre at 0.50 m).
  robot.parts.push_back(OrientedBox::fromMinMax({-0.225, -0.165, -0.44}, {0.225, 0.165, -0.18}));
  // RTS/ScanDrive mount on top of the body, ending 8 cm below the scanner centre.
  robot.parts.push_back(OrientedBox::fromMinMax({-0.08, -0.08, -0.18}, {0.08, 0.08, -0.08}));
  return robot;
}

RobotModel
RobotModel::none(double sensor_height)
{
  RobotModel robot;
  robot.sensor_height = sensor_height;
  return robot;
}

void
RobotModel::boundingBox(Eigen::Vector3d& min, Eigen::Vector3d& max) const
{
  if (parts.empty()) {
    min = max = Eigen::Vector3d::Zero();
    return;
  }
  min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  max = -min;
  for (const OrientedBox& part : parts) {
    // Corners of the part, in the sensor frame.
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3d sign((corner & 1) ? 1.0 : -1.0, (corner & 2) ? 1.0 : -1.0,
                                 (corner & 4) ? 1.0 : -1.0);
      const Eigen::Vector3d p =
          part.getCenter() + part.getRotation() * sign.cwiseProduct(part.getHalfExtents());
      min = min.cwiseMin(p);
      max = max.cwiseMax(p);
    }
  }
}
} // namespace pcl_semantic
