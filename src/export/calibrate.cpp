#include "export/calibrate.hpp"

#include "core/atomic_file.hpp"
#include "track/track_io.hpp"

namespace lipmotion::exports {

MouthCalibration calibrate_to_file(const CalibrateRequest& request) {
  const std::filesystem::path output =
      request.output.empty() ? calibration_file_for(request.face_model) : request.output;
  const std::vector<std::filesystem::path> files = track::expand_track_paths(request.tracks);
  std::vector<std::filesystem::path> inputs = files;
  inputs.push_back(request.face_model);
  ensure_not_an_input(output, inputs);
  const face::AamModel model = face::AamModel::load(request.face_model);
  const std::vector<track::Track> tracks = track::read_tracks(files);
  for (std::size_t i = 0; i < tracks.size(); ++i) face::check_made_for(tracks[i], model, request.face_model, files[i]);
  const MouthCalibration calibration = calibrate_mouth(FaceGeometry(model), tracks);
  calibration.save(output);
  return calibration;
}

}  // namespace lipmotion::exports
