#include <pcl_semantic/simulation/robot_model.h>
#include <pcl_semantic/common/errors.h>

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
RobotModel::wheeled()
{
  RobotModel robot;
  robot.sensor_height = 1.20;
  // Base 90 x 60 x 35 cm, 12 cm above the floor.
  robot.parts.push_back(OrientedBox::fromMinMax({-0.45, -0.30, -1.08}, {0.45, 0.30, -0.73}));
  // Mast from the base to 10 cm below the scanner centre.
  robot.parts.push_back(OrientedBox::fromMinMax({-0.04, -0.04, -0.73}, {0.04, 0.04, -0.10}));
  return robot;
}

RobotModel
RobotModel::compact()
{
  RobotModel robot;
  robot.sensor_height = 0.30;
  // Body 30 x 24 x 12 cm, 4 cm above the floor.
  robot.parts.push_back(OrientedBox::fromMinMax({-0.15, -0.12, -0.26}, {0.15, 0.12, -0.14}));
  // Scanner mount, ending 7 cm below the scanner centre.
  robot.parts.push_back(OrientedBox::fromMinMax({-0.05, -0.05, -0.14}, {0.05, 0.05, -0.07}));
  return robot;
}

std::vector<std::string>
RobotModel::knownNames()
{
  return {"kurt3d", "wheeled", "compact", "none"};
}

RobotModel
RobotModel::byName(const std::string& name)
{
  if (name == "kurt3d")
    return kurt3d();
  if (name == "wheeled")
    return wheeled();
  if (name == "compact")
    return compact();
  if (name == "none")
    return none();
  std::string names;
  for (const std::string& n : knownNames())
    names += (names.empty() ? "" : ", ") + n;
  throw InputError("unknown robot '" + name + "' (known robots: " + names + ")");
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
