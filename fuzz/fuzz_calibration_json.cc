// The calibration files (calibration/io.cc): the four measurement formats the `calibrate` steps
// read (each must write and read back once accepted) and the five results that later steps and the
// pipeline read back. The first input byte picks the reader, the rest is the file.
#include <cstddef>
#include <cstdint>
#include <string>

#include "calibration/io.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace dlppf;
  using fuzz::RoundTrip;
  if (size < 1) return 0;
  const int kind = data[0] % 10;
  const std::string path = fuzz::WriteInput(data + 1, size - 1, "calibration.json");
  const auto same = [](const auto&, const auto&) { return true; };
  switch (kind) {
    case 0:
      RoundTrip(path, ReadPivotMeasurements, WritePivotMeasurements);
      break;
    case 1:
      RoundTrip(path, ReadTurntableMeasurements, WriteTurntableMeasurements, same);
      break;
    case 2:
      RoundTrip(path, ReadBoardMeasurements, WriteBoardMeasurements, same);
      break;
    case 3:
      RoundTrip(path, ReadPlacementMeasurements, WritePlacementMeasurements, same);
      break;
    default:
      fuzz::Refusable([&] {
        Pose T;
        double offset;
        switch (kind) {
          case 4:
            ReadPivotTip(path);
            break;
          case 5:
            ReadTurntableCalibration(path, &T, &offset);
            break;
          case 6:
            ReadHandEyeCalibration(path);
            break;
          case 7:
            ReadTopCameraCalibration(path);
            break;
          case 8:
            ReadPlacementCalibration(path);
            break;
          default:
            MeasurementFormat(path);
            break;
        }
      });
  }
  return 0;
}
