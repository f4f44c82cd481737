#include "oat/estimation/filter_driver.h"

namespace oat::estimation {

void FilterSummary::Warn(std::string message) {
  if (warnings.size() < kMaxWarnings) warnings.push_back(std::move(message));
}

std::string FilterSummary::BriefCounts() const {
  return std::to_string(updates) + " updates (" + std::to_string(updates_rejected) + " refused), " +
         std::to_string(imu_gaps) + " IMU gaps, " + std::to_string(warnings.size()) + " warnings";
}

void CheckDatasetFor(const sensor::Dataset& dataset, sensor::SensorMode mode,
                     std::string_view filter_name, std::string_view caller, std::string_view hint) {
  const std::string who(caller);
  if (dataset.calibration.mode != mode) {
    std::string message = who + ": the dataset's sensor is '" +
                          sensor::SensorModeName(dataset.calibration.mode) + "', the ";
    message += filter_name;
    message += " needs '" + sensor::SensorModeName(mode) + "' (";
    message += hint;
    message += ')';
    throw Error(message);
  }
  if (dataset.imu.empty()) throw Error(who + ": the dataset has no IMU samples");
}

}  // namespace oat::estimation
