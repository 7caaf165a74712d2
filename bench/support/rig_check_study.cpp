#include "bench/support/rig_check_study.hpp"

#include <Eigen/Geometry>
#include <cstdio>

namespace spancal::study {

const char* const kAxisName[kMovementAxes] = {
    "rotation about x (″)",     "rotation about y (″)",     "rotation about z (″)",
    "translation along x (mm)", "translation along y (mm)", "translation along z (mm)"};

CommandLine& addRigStudyOptions(CommandLine& cl, RigStudyOptions& o) {
  return cl.option("--rigs", o.rigs)
      .option("--checks", o.checks)
      .option("--noise", o.noise)
      .option("--blur", o.blur)
      .option("--seed", o.seed);
}

std::vector<double> movementGrid(int axis, double rotation_limit_arcsec,
                                 double translation_limit_mm) {
  std::vector<double> g;
  const bool rot = isRotationAxis(axis);
  const double start = rot ? 0.25 : 0.001;  // arcsec / mm
  const double limit = rot ? rotation_limit_arcsec : translation_limit_mm;
  // Each size is the one before ×1.2 (repeated products, as the documented grids were made).
  double m = start;
  while (m < limit) {
    g.push_back(m);
    m *= 1.2;
  }
  return g;
}

Eigen::Matrix<double, 6, 1> axisMovement(int axis, double magnitude) {
  Eigen::Matrix<double, 6, 1> D = Eigen::Matrix<double, 6, 1>::Zero();
  D(axis) = isRotationAxis(axis) ? magnitude / kRadToArcsec : magnitude;
  return D;
}

Pose movedAlongAxis(const Pose& T_base_cam, int axis, double magnitude) {
  Pose T = T_base_cam;
  if (isRotationAxis(axis))
    T.linear() =
        Eigen::AngleAxisd(magnitude / kRadToArcsec, Eigen::Vector3d::Unit(axis)) * T.linear();
  else
    T.translation() += magnitude * Eigen::Vector3d::Unit(axis - 3);
  return T;
}

ExtrinsicsSolution withCameraMoved(const ExtrinsicsSolution& s, const std::string& camera, int axis,
                                   double magnitude) {
  ExtrinsicsSolution m = s;
  for (auto& c : m.cameras)
    if (c.camera == camera) c.T_base_cam = movedAlongAxis(c.T_base_cam, axis, magnitude);
  return m;
}

double MovementDetections::smallestDetected(int axis, const std::vector<double>& grid,
                                            int checks) const {
  if (checks <= 0) return -1;
  const auto a = count_.find(axis);
  if (a == count_.end()) return -1;
  for (size_t m = 0; m < grid.size(); ++m) {
    const auto it = a->second.find(m);
    if (it != a->second.end() && it->second >= 0.95 * checks) return grid[m];
  }
  return -1;
}

void printSmallestDetectedCell(int axis, double smallest) {
  if (smallest < 0)
    std::printf(" not within the grid |");
  else
    std::printf(isRotationAxis(axis) ? " %.1f |" : " %.3f |", smallest);
}

void VerdictTally::add(CheckVerdict v) {
  ++checks;
  moved += v == CheckVerdict::Moved;
  misfits += v == CheckVerdict::DoesNotFit;
  cannot_tell += v == CheckVerdict::CannotTell;
}

void printFalseAlarmHeader(const char* check_size_column) {
  std::printf(
      "False alarms on the unmoved rig by the false-alarm rate set (nominal α):\n\n"
      "| α set | %s | checks | reported moved | does not fit | false alarms (either) | cannot "
      "tell |\n|---|---|---|---|---|---|---|\n",
      check_size_column);
}

void printFalseAlarmRow(double alpha, int check_size, const VerdictTally& t) {
  const int either = t.moved + t.misfits;
  std::printf("| %.4g | %d | %d | %d (%.2f %%) | %d (%.2f %%) | %d (%.2f %%) | %d |\n", alpha,
              check_size, t.checks, t.moved, 100.0 * t.moved / t.checks, t.misfits,
              100.0 * t.misfits / t.checks, either, 100.0 * either / t.checks, t.cannot_tell);
}

}  // namespace spancal::study
