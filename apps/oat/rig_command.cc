// oat rig import / export: a sensor rig from and to Kalibr's calibration files
// (oat/sensor/kalibr.h, docs/file_formats.md "Kalibr").

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "apps/oat/commands.h"
#include "oat/common/error.h"
#include "oat/common/file_io.h"
#include "oat/common/limits.h"
#include "oat/common/run_record.h"
#include "oat/common/yaml_archive.h"
#include "oat/sensor/dataset.h"
#include "oat/sensor/kalibr.h"

namespace oat::cli {
namespace {

struct RigArgs {
  bool kalibr = false;
  std::vector<std::string> inputs;  // import: camchain, imu; export: the rig
  std::string base, output, extrinsics = "initial";
};

void RequireKalibr(const RigArgs& args, const char* command) {
  if (!args.kalibr) {
    throw Error(std::string("oat rig ") + command +
                ": give the format, --kalibr (the only one supported)");
  }
}

void RunImport(RigArgs args, const Context& context) {
  RequireKalibr(args, "import");
  if (args.inputs.size() != 2) {
    throw Error("oat rig import --kalibr: expected two files, the camchain and the IMU file; got " +
                std::to_string(args.inputs.size()));
  }
  PrepareOutputs({{"camchain", args.inputs[0]}, {"imu", args.inputs[1]}, {"--base", args.base}},
                 {{"-o", &args.output, false, true}});
  const sensor::Calibration base =
      args.base.empty() ? sensor::Calibration{} : sensor::ReadRigFile(args.base);
  const sensor::Calibration rig = sensor::ImportKalibrFiles(args.inputs[0], args.inputs[1], base);
  YAML::Node resolved;
  resolved["camchain"] = args.inputs[0];
  resolved["imu"] = args.inputs[1];
  if (!args.base.empty()) resolved["base"] = args.base;
  resolved["rig"] = WriteYaml(rig);
  WriteResultWithRecord(args.output, sensor::ImportedRigText(rig, args.inputs[0], args.inputs[1]),
                        context.command_line, resolved);
  std::printf(
      "wrote %s (T_IC from cam0's extrinsic, as extrinsics.initial and .true; baseline %.6g m)\n",
      args.output.c_str(), rig.baseline);
}

void RunExport(RigArgs args, const Context& context) {
  RequireKalibr(args, "export");
  if (args.inputs.size() != 1) {
    throw Error("oat rig export --kalibr: expected one rig file; got " +
                std::to_string(args.inputs.size()));
  }
  auto [camchain, imu] = KalibrPathsOf(args.output, "-o");
  PrepareOutputs({{"rig", args.inputs[0]}},
                 {{"-o (camchain)", &camchain, false, true}, {"-o (imu)", &imu}});
  sensor::ExportedExtrinsics which;
  if (args.extrinsics == "initial") {
    which = sensor::ExportedExtrinsics::kInitial;
  } else if (args.extrinsics == "true") {
    which = sensor::ExportedExtrinsics::kTrue;
  } else {
    throw Error("--extrinsics = '" + args.extrinsics + "': expected initial or true");
  }
  const sensor::KalibrFiles files =
      sensor::ExportKalibr(sensor::ReadRigFile(args.inputs[0]), which);
  YAML::Node resolved;
  resolved["rig"] = args.inputs[0];
  resolved["extrinsics"] = args.extrinsics;
  resolved["imu"] = imu;
  WriteResultWithRecord(camchain, files.camchain, context.command_line, resolved,
                        {{imu, files.imu}});
  std::printf("wrote %s and %s\n", camchain.c_str(), imu.c_str());
}

}  // namespace

KalibrPaths KalibrPathsOf(const std::string& prefix, const std::string& flag) {
  if (prefix.empty() || prefix.back() == '/') {
    throw Error(flag + " = '" + prefix +
                "': expected a PREFIX of file names (PREFIX-camchain.yaml, PREFIX-imu.yaml)");
  }
  return {prefix + "-camchain.yaml", prefix + "-imu.yaml"};
}

void AddRigCommand(CLI::App& app, const Context& context) {
  CLI::App* rig = app.add_subcommand("rig", "Import a sensor rig from Kalibr, export one to it");
  rig->require_subcommand(1);

  auto import_args = std::make_shared<RigArgs>();
  CLI::App* import_cmd = rig->add_subcommand(
      "import",
      "A rig (calibration.yaml's layout, what --rig reads) from Kalibr's camchain (or "
      "OpenVINS's kalibr_imucam_chain.yaml) and IMU file. T_IC = cam0's T_cam_imu^-1 (or "
      "OpenVINS's T_imu_cam) is the user's best guess: extrinsics.initial (the planners' "
      "nominal, the estimators' start) and extrinsics.true alike. Camera rate, pixel noise, "
      "pose sensor and prior sigma come from --base (else the defaults)");
  import_cmd->add_flag("--kalibr", import_args->kalibr, "The inputs are Kalibr's files")
      ->required();
  import_cmd->add_option("files", import_args->inputs, "CAMCHAIN.yaml IMU.yaml")
      ->required()
      ->check(CLI::ExistingFile);
  import_cmd
      ->add_option("--base", import_args->base,
                   "A rig (calibration.yaml) for what Kalibr does not give")
      ->check(CLI::ExistingFile);
  import_cmd->add_option("-o,--output", import_args->output, "The rig file to write")->required();
  import_cmd->callback([import_args, &context] { RunImport(*import_args, context); });

  auto export_args = std::make_shared<RigArgs>();
  CLI::App* export_cmd = rig->add_subcommand(
      "export",
      "Kalibr's files of a rig: PREFIX-camchain.yaml (cam0, cam1 with T_cam_imu = T_IC^-1, "
      "cam1's T_cn_cnm1 = T_C0C1^-1) and PREFIX-imu.yaml (Kalibr's input imu.yaml)");
  export_cmd->add_flag("--kalibr", export_args->kalibr, "Write Kalibr's files")->required();
  export_cmd->add_option("rig", export_args->inputs, "The rig (calibration.yaml's layout)")
      ->required()
      ->check(CLI::ExistingFile);
  export_cmd->add_option("-o,--output", export_args->output, "PREFIX of the two files")->required();
  export_cmd->add_option("--extrinsics", export_args->extrinsics,
                         "Which T_IC to write: initial (default) or true");
  export_cmd->callback([export_args, &context] { RunExport(*export_args, context); });
}

}  // namespace oat::cli
