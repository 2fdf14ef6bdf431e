#pragma once
/// Host-side model loading with urdfdom: URDF file -> wbc::UrdfLinkRecord/UrdfJointRecord ->
/// wbc::buildModel(). Host only (allocates, throws). Board builds use the generated header.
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
  friend UrdfRecords readUrdfString(const std::string& xml, const std::string& source);
  std::shared_ptr<urdf::ModelInterface> model_;
  std::string source_;
  std::vector<UrdfLinkRecord> links_;
  std::vector<UrdfJointRecord> joints_;
};

/// Parses URDF text with urdfdom. `source` is used in error messages (e.g. the file name).
UrdfRecords readUrdfString(const std::string& xml, const std::string& source = "<string>");
/// Reads and parses a URDF file.
UrdfRecords readUrdfFile(const std::string& path);

/// "file: joint 'x': <reason>" for a failed build.
std::string formatBuildError(const std::string& source, const ModelBuildResult& result);

/// Loads a URDF file into `model`; throws UrdfLoadError naming the element at fault.
template <int NJ, int NF>
void loadModel(const std::string& urdf_path, const RobotDescription& description, Model<NJ, NF>& model) {
  const UrdfRecords records = readUrdfFile(urdf_path);
  const ModelBuildResult result = buildModel(description, records.view(), model);
  if (!result.ok()) throw UrdfLoadError(formatBuildError(records.source(), result));
}

}  // namespace wbc::tools
