#pragma once
/// Host-side model loading with urdfdom: URDF file -> wbc::UrdfLinkRecord/UrdfJointRecord ->
/// wbc::buildModel(). Host only (allocates, throws). Board builds use the generated header.
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "wbc/core/model_builder.hpp"

namespace urdf {
class ModelInterface;
}

namespace wbc::tools {

/// Thrown for any URDF that cannot become a Model; what() names the file and the element.
class UrdfLoadError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The URDF's records, plus the storage the records' strings point into.
class UrdfRecords {
 public:
  UrdfView view() const;
  const std::shared_ptr<urdf::ModelInterface>& urdfdomModel() const { return model_; }
  const std::string& source() const { return source_; }

 private:
  friend UrdfRecords readUrdfString(const std::string& xml, const std::string& source, InertiaPolicy policy);
  std::shared_ptr<urdf::ModelInterface> model_;
  std::string source_;
  std::vector<UrdfLinkRecord> links_;
  std::vector<UrdfJointRecord> joints_;
};

/// Parses URDF text with urdfdom. `source` is used in error messages (e.g. the file name). With
/// InertiaPolicy::kNearestValid an inertia that only breaks the triangle inequality is let
/// through (buildModel with the same policy repairs it).
UrdfRecords readUrdfString(const std::string& xml, const std::string& source = "<string>",
                           InertiaPolicy policy = InertiaPolicy::kReject);
/// Reads and parses a URDF file.
UrdfRecords readUrdfFile(const std::string& path, InertiaPolicy policy = InertiaPolicy::kReject);

/// "file: joint 'x': <reason>" for a failed build.
std::string formatBuildError(const std::string& source, const ModelBuildResult& result);

/// "file: note: replaced N inertia(s) that break the triangle inequality by the nearest valid one
/// (InertiaPolicy::kNearestValid), the first link 'x'", or "" if none repaired.
std::string formatRepairNote(const std::string& source, const ModelBuildResult& result);

/// Loads a URDF file into `model`; throws UrdfLoadError naming the element at fault. With
/// options.inertia = kNearestValid, a repaired inertia is reported on stderr (formatRepairNote).
template <int NJ, int NF>
void loadModel(const std::string& urdf_path, const RobotDescription& description, Model<NJ, NF>& model,
               const ModelBuildOptions& options = {}) {
  const UrdfRecords records = readUrdfFile(urdf_path, options.inertia);
  const ModelBuildResult result = buildModel(description, records.view(), model, options);
  if (!result.ok()) throw UrdfLoadError(formatBuildError(records.source(), result));
  if (result.repaired_inertias > 0) std::fprintf(stderr, "%s\n", formatRepairNote(records.source(), result).c_str());
}

}  // namespace wbc::tools
