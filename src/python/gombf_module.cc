// The `gombf` Python module (pybind11): the library's face model, tracker, frame sources and output
// smoothing for Python scripts. A thin layer: loading goes through TrackingResources and
// TrackingResources::MakeTracker (what `gombf track` runs), blendshape names through
// ArkitBlendshapeMap; this file only converts between NumPy / Python values and the library's types,
// checks what Python hands in, and releases the GIL around everything slow (loading, tracking, decoding,
// mesh evaluation).
//
// Errors: gombf::Error from loading becomes gombf.Error (a RuntimeError) with the library's message; a
// bad argument (an option out of range, an image of the wrong dtype or shape, a frame of another size)
// is a ValueError, a value of the wrong type a TypeError, an unknown option a TypeError naming it.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <numbers>
#include <optional>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "gombf/core/error.h"
#include "gombf/core/version.h"
#include "gombf/io/frame_source.h"
#include "gombf/model/arkit_blendshapes.h"
#include "gombf/model/face_model.h"
#include "gombf/model/model_file.h"
#include "gombf/tracking/output_smoothing.h"
#include "gombf/tracking/tracker.h"
#include "gombf/tracking/tracking_resources.h"

namespace py = pybind11;

namespace gombf::python {
namespace {

constexpr double kDegreesPerRadian = 180.0 / std::numbers::pi;

// gombf.FaceModel: one loaded model, shared (read-only) by every tracker and result made from it.
struct PyFaceModel {
  std::filesystem::path path;
  std::shared_ptr<const FaceModel> model;
};

// The model's expressions mapped onto ARKit's 52 names, or why they cannot be (a model whose
// expression names are not ICT's): then only TrackResult.expressions is available.
struct ArkitMapping {
  std::optional<ArkitBlendshapeMap> map;
  std::string unavailable_reason;

  explicit ArkitMapping(const FaceModel& model) {
    try {
      map.emplace(model.expression_names);
    } catch (const Error& e) {
      unavailable_reason = e.what();
    }
  }
};

// gombf.TrackResult: one frame's result, with what vertices() needs (the model and α at that frame).
struct PyTrackResult {
  FrameResult frame;
  std::shared_ptr<const FaceModel> model;
  std::shared_ptr<const ArkitMapping> arkit;
  Eigen::VectorXd identity;
};

void RequireFace(const PyTrackResult& result, const char* what) {
  if (!result.frame.success)
    throw py::value_error(fmt::format("gombf.TrackResult.{}: frame {} has no face ({})", what,
                                      result.frame.frame_number, result.frame.failure_reason));
}

py::object Landmarks(const PyTrackResult& result) {
  if (!result.frame.success) return py::none();
  py::array_t<double> points({kNumLandmarks, 2});
  auto out = points.mutable_unchecked<2>();
  for (int i = 0; i < kNumLandmarks; ++i) {
    out(i, 0) = result.frame.landmarks_px(0, i);
    out(i, 1) = result.frame.landmarks_px(1, i);
  }
  return std::move(points);
}

py::object Blendshapes(const PyTrackResult& result) {
  if (!result.frame.success) return py::none();
  if (!result.arkit->map)
    throw py::value_error("gombf.TrackResult.blendshapes: this face model's expressions have no ARKit mapping: " +
                          result.arkit->unavailable_reason + " (TrackResult.expressions has the raw weights)");
  const std::array<float, kArkitBlendshapeCount> values =
      result.arkit->map->Map(Eigen::VectorXd(result.frame.motion.expression()));
  py::dict blendshapes;
  const auto names = ArkitBlendshapeNames();
  for (int i = 0; i < kArkitBlendshapeCount; ++i) blendshapes[py::str(std::string(names[i]))] = values[i];
  return std::move(blendshapes);
}

py::object Expressions(const PyTrackResult& result) {
  if (!result.frame.success) return py::none();
  py::dict expressions;
  const auto delta = result.frame.motion.expression();
  for (int i = 0; i < delta.size(); ++i) expressions[py::str(result.model->expression_names[i])] = delta[i];
  return std::move(expressions);
}

py::object RotationDegrees(const PyTrackResult& result) {
  if (!result.frame.success) return py::none();
  const Eigen::Vector3d rotation = result.frame.motion.rotation();
  return py::make_tuple(rotation[0] * kDegreesPerRadian, rotation[1] * kDegreesPerRadian,
                        rotation[2] * kDegreesPerRadian);
}

py::object TranslationCm(const PyTrackResult& result) {
  if (!result.frame.success) return py::none();
  const Eigen::Vector3d t = result.frame.motion.translation_cm();
  return py::make_tuple(t[0], t[1], t[2]);
}

// The full mesh (N × 3, cm) with α and δ applied: in the OpenCV camera frame (R·v + t, what
// `gombf track --obj-frame camera` writes) or in the model frame without the pose.
py::array_t<float> Vertices(const PyTrackResult& result, const std::string& frame) {
  RequireFace(result, "vertices()");
  if (frame != "camera" && frame != "model")
    throw py::value_error(
        fmt::format("gombf.TrackResult.vertices(): frame must be 'camera' or 'model', not '{}'", frame));
  const int count = result.model->num_vertices();
  py::array_t<float> out({count, 3});
  float* data = out.mutable_data();
  {
    py::gil_scoped_release release;
    const Eigen::Matrix3Xf in_model = result.model->Vertices(
        result.identity.cast<float>(), Eigen::VectorXd(result.frame.motion.expression()).cast<float>());
    Eigen::Map<Eigen::Matrix3Xf> vertices(data, 3, count);  // row-major N × 3 = column-major 3 × N
    if (frame == "camera") {
      const Eigen::Matrix3f rotation = result.frame.motion.R_cam_from_model().cast<float>();
      const Eigen::Vector3f translation = Eigen::Vector3d(result.frame.motion.translation_cm()).cast<float>();
      vertices = (rotation * in_model).colwise() + translation;
    } else {
      vertices = in_model;
    }
  }
  return out;
}

std::string ResultRepr(const PyTrackResult& result) {
  const FrameResult& f = result.frame;
  if (!f.success)
    return fmt::format("<gombf.TrackResult frame {} success=False ({})>", f.frame_number, f.failure_reason);
  const Eigen::Vector3d r = f.motion.rotation() * kDegreesPerRadian;
  return fmt::format(
      "<gombf.TrackResult frame {} success=True {} confidence={:.3f} yaw={:.1f} pitch={:.1f} roll={:.1f}>",
      f.frame_number, ResultOriginName(f.source), f.confidence, r[0], r[1], r[2]);
}

// ---- options -------------------------------------------------------------------------------------

std::string TypeName(const py::handle& value) { return py::str(py::type::of(value).attr("__name__")); }

// Python ints (and NumPy integers), never bools: `starts=True` is a mistake, not 1.
int IntOption(const std::string& key, const py::handle& value) {
  if (py::isinstance<py::bool_>(value) || !PyIndex_Check(value.ptr()))
    throw py::type_error(fmt::format("gombf.FaceTracker: option {} must be an int, not {}", key, TypeName(value)));
  const long long v = value.cast<long long>();
  if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
    throw py::value_error(fmt::format("gombf.FaceTracker: option {} = {} is out of range", key, v));
  return static_cast<int>(v);
}

double FloatOption(const std::string& key, const py::handle& value) {
  if (py::isinstance<py::bool_>(value) || py::isinstance<py::str>(value) || !PyNumber_Check(value.ptr()))
    throw py::type_error(fmt::format("gombf.FaceTracker: option {} must be a number, not {}", key, TypeName(value)));
  return py::float_(py::reinterpret_borrow<py::object>(value)).cast<double>();
}

bool BoolOption(const std::string& key, const py::handle& value) {
  if (!py::isinstance<py::bool_>(value))
    throw py::type_error(
        fmt::format("gombf.FaceTracker: option {} must be True or False, not {}", key, TypeName(value)));
  return value.cast<bool>();
}

std::filesystem::path PathOption(const std::string& key, const py::handle& value) {
  if (!py::isinstance<py::str>(value) && !py::hasattr(value, "__fspath__"))
    throw py::type_error(
        fmt::format("gombf.FaceTracker: option {} must be a path (str or os.PathLike), not {}", key, TypeName(value)));
  return value.cast<std::filesystem::path>();
}

struct TrackerSetup {
  TrackerOptions tracker;
  TrackingLoadOptions load;
  std::optional<OutputSmoothingOptions> smoothing;  // set: results are smoothed (OutputSmoother)
};

using OptionSetter = std::function<void(TrackerSetup&, const std::string&, const py::handle&)>;

// The TrackerOptions fields (tracking/tracker.h) gombf.FaceTracker takes by their own names: one table
// for the keyword parsing and for FaceTracker.options().
using TrackerField = std::variant<int TrackerOptions::*, double TrackerOptions::*, bool TrackerOptions::*>;
const std::vector<std::pair<std::string, TrackerField>>& TrackerFields() {
  static const std::vector<std::pair<std::string, TrackerField>> fields = {
      {"starts", &TrackerOptions::starts},
      {"confidence_threshold", &TrackerOptions::confidence_threshold},
      {"redetect_interval", &TrackerOptions::redetect_interval},
      {"redetect_max_interval", &TrackerOptions::redetect_max_interval},
      {"identity_frames", &TrackerOptions::identity_frames},
      {"threads", &TrackerOptions::threads},
      {"velocity_damping", &TrackerOptions::velocity_damping},
      {"spread_starts_over_pose", &TrackerOptions::spread_starts_over_pose},
      {"outlier_start_distance", &TrackerOptions::outlier_start_distance},
      {"merge_starts_after", &TrackerOptions::merge_starts_after},
      {"starts_after_merge", &TrackerOptions::starts_after_merge},
      {"verify_every", &TrackerOptions::verify_every},
      {"verify_misses", &TrackerOptions::verify_misses},
      {"mirror_track", &TrackerOptions::mirror_track},
      {"mirror_max_disagreement", &TrackerOptions::mirror_max_disagreement},
      {"mirror_starts", &TrackerOptions::mirror_starts},
  };
  return fields;
}
// TrackerOptions::calibration's fields, as keywords calibration_<field>.
using CalibrationField = std::variant<int LandmarkCalibrationOptions::*, double LandmarkCalibrationOptions::*>;
const std::vector<std::pair<std::string, CalibrationField>>& CalibrationFields() {
  static const std::vector<std::pair<std::string, CalibrationField>> fields = {
      {"calibration_frames", &LandmarkCalibrationOptions::frames},
      {"calibration_weight", &LandmarkCalibrationOptions::weight},
      {"calibration_max_disagreement", &LandmarkCalibrationOptions::max_disagreement},
  };
  return fields;
}

// A keyword's value into an option field, checked by the field's type (bool, int or floating point).
template <typename Value>
void AssignOption(Value& target, const std::string& key, const py::handle& value) {
  if constexpr (std::is_same_v<Value, bool>)
    target = BoolOption(key, value);
  else if constexpr (std::is_same_v<Value, int>)
    target = IntOption(key, value);
  else
    target = FloatOption(key, value);
}

// One entry per keyword of gombf.FaceTracker: the TrackerFields, the camera (CameraSpec), dlib's shape
// predictor file, and the output smoothing.
const std::map<std::string, OptionSetter>& OptionSetters() {
  static const std::map<std::string, OptionSetter> setters = [] {
    std::map<std::string, OptionSetter> s;
    for (const auto& [name, field] : TrackerFields()) {
      s[name] = [field](TrackerSetup& o, const std::string& k, const py::handle& v) {
        std::visit([&](auto member) { AssignOption(o.tracker.*member, k, v); }, field);
      };
    }
    for (const auto& [name, field] : CalibrationFields()) {
      s[name] = [field](TrackerSetup& o, const std::string& k, const py::handle& v) {
        std::visit([&](auto member) { AssignOption(o.tracker.calibration.*member, k, v); }, field);
      };
    }
    s["focal_length_px"] = [](TrackerSetup& o, const std::string& k, const py::handle& v) {
      o.tracker.camera.focal_length_px = FloatOption(k, v);
      o.tracker.camera.source = fmt::format("focal_length_px={}", *o.tracker.camera.focal_length_px);
    };
    s["principal_point_px"] = [](TrackerSetup& o, const std::string& k, const py::handle& v) {
      if (!py::isinstance<py::sequence>(v) || py::isinstance<py::str>(v) || py::len(v) != 2)
        throw py::type_error(fmt::format("gombf.FaceTracker: option {} must be a pair (x, y) of pixels", k));
      const py::sequence xy = py::reinterpret_borrow<py::sequence>(v);
      o.tracker.camera.principal_point_px = Eigen::Vector2d(FloatOption(k, xy[0]), FloatOption(k, xy[1]));
      o.tracker.camera.source = "principal_point_px";
    };
    s["calibration_file"] = [](TrackerSetup& o, const std::string& k, const py::handle& v) {
      const std::filesystem::path file = PathOption(k, v);
      o.tracker.camera = CameraSpec::FromCalibrationFile(file);
    };
    s["shape_predictor"] = [](TrackerSetup& o, const std::string& k, const py::handle& v) {
      o.load.shape_predictor = PathOption(k, v);
    };
    // smooth=True (the defaults), False, or {group: {parameter: value}} for the groups to change, e.g.
    // {"face_motion": {"beta": 8}, "landmarks": {"min_cutoff_hz": 1}} (the names of kSmoothingGroups and
    // OneEuroParameters::ToJson).
    s["smooth"] = [](TrackerSetup& o, const std::string& k, const py::handle& v) {
      if (!py::isinstance<py::dict>(v)) {
        if (BoolOption(k, v))
          o.smoothing.emplace();
        else
          o.smoothing.reset();
        return;
      }
      OutputSmoothingOptions options;
      for (const auto& [group_key, parameters] : py::reinterpret_borrow<py::dict>(v)) {
        const std::string group = py::str(group_key);
        const auto named = std::ranges::find(kSmoothingGroups, group, &SmoothingGroup::name);
        if (named == kSmoothingGroups.end())
          throw py::type_error(
              fmt::format("gombf.FaceTracker: smooth: unknown group '{}' (expression, rotation, "
                          "translation, landmarks, face_motion)",
                          group));
        if (!py::isinstance<py::dict>(parameters))
          throw py::type_error(fmt::format("gombf.FaceTracker: smooth['{}'] must be a dict of parameters, not {}",
                                           group, TypeName(parameters)));
        OneEuroParameters& p = options.*named->parameters;
        for (const auto& [parameter_key, value] : py::reinterpret_borrow<py::dict>(parameters)) {
          const std::string parameter = py::str(parameter_key);
          const std::string name = fmt::format("smooth['{}']['{}']", group, parameter);
          if (parameter == "min_cutoff_hz")
            p.min_cutoff_hz = FloatOption(name, value);
          else if (parameter == "beta")
            p.beta = FloatOption(name, value);
          else if (parameter == "d_cutoff_hz")
            p.derivative_cutoff_hz = FloatOption(name, value);
          else if (parameter == "predict")
            p.predict = BoolOption(name, value);
          else
            throw py::type_error(
                fmt::format("gombf.FaceTracker: smooth['{}']: unknown parameter '{}' (min_cutoff_hz, "
                            "beta, d_cutoff_hz, predict)",
                            group, parameter));
        }
      }
      o.smoothing = options;
    };
    return s;
  }();
  return setters;
}

// The keyword arguments in a fixed order (the calibration file first, so that it cannot silently replace
// a focal length given beside it: that combination is refused below).
TrackerSetup ParseTrackerOptions(const py::kwargs& kwargs) {
  const auto& setters = OptionSetters();
  TrackerSetup setup;
  std::vector<std::string> keys;
  for (const auto& item : kwargs) keys.push_back(py::str(item.first));
  for (const std::string& key : keys)
    if (!setters.count(key)) {
      std::vector<std::string> known;
      for (const auto& [name, setter] : setters) known.push_back(name);
      throw py::type_error(
          fmt::format("gombf.FaceTracker: unknown option '{}' (options: {})", key, fmt::join(known, ", ")));
    }
  const bool calibrated = kwargs.contains("calibration_file");
  if (calibrated && (kwargs.contains("focal_length_px") || kwargs.contains("principal_point_px")))
    throw py::value_error(
        "gombf.FaceTracker: calibration_file gives the focal length and principal point: leave out focal_length_px "
        "and principal_point_px");
  try {
    if (calibrated) setters.at("calibration_file")(setup, "calibration_file", kwargs["calibration_file"]);
    for (const std::string& key : keys)
      if (key != "calibration_file") setters.at(key)(setup, key, kwargs[py::str(key)]);
    setup.tracker.Validate();
    if (setup.smoothing) setup.smoothing->Validate();
  } catch (const Error& e) {
    throw py::value_error(e.what());
  }
  return setup;
}

// ---- images ----------------------------------------------------------------------------------------

// As Python prints a tuple: (240,), (240, 320, 3).
std::string TupleText(const std::vector<py::ssize_t>& values) {
  return values.size() == 1 ? fmt::format("({},)", values[0]) : fmt::format("({})", fmt::join(values, ", "));
}

// A cv::Mat over the array's memory (no copy). Rows may have any step (a crop of a larger frame); the
// pixels of a row must be contiguous.
cv::Mat ImageView(const py::handle& object, const char* where) {
  if (!py::isinstance<py::array>(object))
    throw py::type_error(fmt::format("{}: image must be a numpy.ndarray (H×W×3 uint8 BGR or H×W uint8 grey), not {}",
                                     where, TypeName(object)));
  const py::array image = py::reinterpret_borrow<py::array>(object);
  if (!image.dtype().is(py::dtype::of<uint8_t>()))
    throw py::value_error(
        fmt::format("{}: image must have dtype uint8, not {} (convert with image.astype(numpy.uint8))", where,
                    std::string(py::str(image.dtype()))));
  const int ndim = static_cast<int>(image.ndim());
  std::vector<py::ssize_t> shape(image.shape(), image.shape() + ndim);
  const int channels = ndim == 3 ? static_cast<int>(shape[2]) : 1;
  if (!(ndim == 2 || (ndim == 3 && (channels == 3 || channels == 1))))
    throw py::value_error(
        fmt::format("{}: image must be H×W×3 (BGR) or H×W (grey), not of shape {}", where, TupleText(shape)));
  if (shape[0] < 1 || shape[1] < 1)
    throw py::value_error(fmt::format("{}: image is empty (shape {})", where, TupleText(shape)));
  if (shape[0] > std::numeric_limits<int>::max() || shape[1] > std::numeric_limits<int>::max())
    throw py::value_error(fmt::format("{}: image of shape {} is too large", where, TupleText(shape)));
  const py::ssize_t* strides = image.strides();
  const bool pixels_contiguous = ndim == 2 ? strides[1] == 1 : strides[2] == 1 && strides[1] == channels;
  if (!pixels_contiguous || strides[0] < shape[1] * channels)
    throw py::value_error(fmt::format(
        "{}: the image's rows are not contiguous in memory (strides {}): pass numpy.ascontiguousarray(image)", where,
        TupleText(std::vector<py::ssize_t>(strides, strides + ndim))));
  return cv::Mat(static_cast<int>(shape[0]), static_cast<int>(shape[1]), CV_8UC(channels),
                 const_cast<void*>(image.data()), static_cast<size_t>(strides[0]));
}

// The frame as a NumPy array without a copy: the array owns a heap cv::Mat that holds the pixels.
py::array ImageArray(cv::Mat image) {
  if (!image.isContinuous()) image = image.clone();
  auto* owner = new cv::Mat(std::move(image));
  py::capsule free_when_done(owner, [](void* p) { delete static_cast<cv::Mat*>(p); });
  const py::ssize_t rows = owner->rows, cols = owner->cols, channels = owner->channels();
  if (channels == 1) return py::array_t<uint8_t>({rows, cols}, {cols, py::ssize_t{1}}, owner->data, free_when_done);
  return py::array_t<uint8_t>({rows, cols, channels}, {cols * channels, channels, py::ssize_t{1}}, owner->data,
                              free_when_done);
}

// ---- the tracker -----------------------------------------------------------------------------------

// gombf.FaceTracker. Loading (the tracker file, dlib's predictor) and every frame run without the GIL;
// a mutex keeps one frame at a time per tracker, so sharing one tracker between threads is safe (but
// serial: give each thread its own tracker to track in parallel).
class PyFaceTracker {
 public:
  PyFaceTracker(std::shared_ptr<PyFaceModel> model, std::filesystem::path tracker_path, TrackerSetup setup)
      : model_(std::move(model)), tracker_path_(std::move(tracker_path)), setup_(std::move(setup)) {
    resources_ = std::make_unique<TrackingResources>(model_->model, tracker_path_, setup_.load);
    tracker_ = resources_->MakeTracker(setup_.tracker);
    arkit_ = std::make_shared<const ArkitMapping>(*model_->model);
    if (setup_.smoothing) smoother_.emplace(*setup_.smoothing);
  }

  PyTrackResult Track(const py::handle& image_object, double timestamp_ms) {
    const cv::Mat image = ImageView(image_object, "gombf.FaceTracker.track");
    if (!std::isfinite(timestamp_ms))
      throw py::value_error(fmt::format("gombf.FaceTracker.track: timestamp_ms must be finite, not {}", timestamp_ms));
    // The array stays alive (the caller holds it) while the GIL is released.
    PyTrackResult result;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      try {
        result.frame = tracker_->Track(image, timestamp_ms);
        if (smoother_) result.frame = smoother_->Apply(result.frame, timestamp_ms);
      } catch (const Error& e) {
        throw py::value_error(e.what());  // the frame (its size, its timestamp) is what was wrong
      }
      if (result.frame.success) result.identity = tracker_->identity();
    }
    result.model = model_->model;
    result.arkit = arkit_;
    return result;
  }

  std::shared_ptr<PyFaceModel> model() const { return model_; }
  const std::filesystem::path& tracker_path() const { return tracker_path_; }
  double pixel_origin() const { return resources_->trained.training.pixel_origin; }
  int stages() const { return resources_->trained.cascade.num_stages(); }
  py::dict options() const {
    py::dict d;
    for (const auto& [name, field] : TrackerFields())
      std::visit([&](auto member) { d[py::str(name)] = setup_.tracker.*member; }, field);
    for (const auto& [name, field] : CalibrationFields())
      std::visit([&](auto member) { d[py::str(name)] = setup_.tracker.calibration.*member; }, field);
    d["smooth"] = setup_.smoothing.has_value();
    // The parameters in use, {group: {min_cutoff_hz, beta, d_cutoff_hz, predict}}, or None.
    d["smoothing"] = setup_.smoothing ? py::module_::import("json").attr("loads")(setup_.smoothing->ToJson().dump())
                                      : py::object(py::none());
    return d;
  }
  py::dict Summary() {
    std::lock_guard<std::mutex> lock(mutex_);
    const TrackingSummary& s = tracker_->summary();
    py::dict d;
    d["frames"] = s.frames;
    d["tracked"] = s.tracked;
    d["initialised_frames"] = s.initialized_frames;
    d["reinitialisations"] = s.reinitializations;
    d["detection_attempts"] = s.detection_attempts;
    d["losses"] = s.losses;
    // Inside the library's Track (no binding): wall and this thread's CPU time per frame.
    d["regression_frames"] = s.regression.frames;
    d["regression_ms_per_frame"] = s.regression.ms_per_frame();
    d["regression_cpu_ms_per_frame"] = s.regression.cpu_ms_per_frame();
    d["init_frames"] = s.init.frames;
    d["init_ms_per_frame"] = s.init.ms_per_frame();
    return d;
  }
  double startup_ms() const { return resources_->times.total_ms; }

 private:
  std::shared_ptr<PyFaceModel> model_;
  std::filesystem::path tracker_path_;
  TrackerSetup setup_;
  std::unique_ptr<TrackingResources> resources_;
  std::unique_ptr<FaceTracker> tracker_;
  std::shared_ptr<const ArkitMapping> arkit_;
  std::optional<OutputSmoother> smoother_;
  std::mutex mutex_;
};

// ---- frame sources ---------------------------------------------------------------------------------

// gombf.FrameSource: iterating yields (image, timestamp_ms), image H×W×3 uint8 BGR.
class PyFrameSource {
 public:
  explicit PyFrameSource(std::unique_ptr<FrameSource> source) : source_(std::move(source)) {}

  py::object Next() {
    Frame frame;
    bool more = false;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      more = source_->Next(frame);
    }
    if (!more) throw py::stop_iteration();
    return py::make_tuple(ImageArray(std::move(frame.image_bgr)), frame.timestamp_ms);
  }
  const FrameSource& source() const { return *source_; }

 private:
  std::unique_ptr<FrameSource> source_;
  std::mutex mutex_;
};

template <typename F>
auto WithoutGil(F&& f) {
  py::gil_scoped_release release;
  return f();
}

}  // namespace
}  // namespace gombf::python

PYBIND11_MODULE(gombf, m) {
  using namespace gombf;
  using namespace gombf::python;
  m.doc() = "gombf: real-time 3D face tracking (GoMBF-Cascade) with ARKit blendshapes";
  // Every image goes in and out as a NumPy array: without numpy, fail at the import with what to do, not at
  // the first frame.
  try {
    py::module_::import("numpy");
  } catch (py::error_already_set& e) {
    if (!e.matches(PyExc_ImportError)) throw;
    throw py::import_error(
        fmt::format("gombf needs numpy, which this Python ({}) cannot import. The module was built for {}: run that "
                    "interpreter, or install numpy into this one (for another Python version also rebuild gombf with "
                    "-DPython3_EXECUTABLE=this interpreter)",
                    py::module_::import("sys").attr("executable").cast<std::string>(), GOMBF_PYTHON_EXECUTABLE));
  }
  m.attr("__version__") = gombf::kVersion;
  static py::exception<Error> error(m, "Error", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      error(e.what());
    }
  });

  m.def(
      "arkit_blendshape_names",
      [] {
        std::vector<std::string> names;
        for (std::string_view name : ArkitBlendshapeNames()) names.emplace_back(name);
        return names;
      },
      "The 52 ARKit blendshape names (camelCase) in the order of Apple's documentation.");

  py::class_<PyFaceModel, std::shared_ptr<PyFaceModel>>(m, "FaceModel",
                                                        "A gombf face model (.gfm, e.g. `gombf model import-ict`).")
      .def(py::init([](const std::filesystem::path& path) {
             auto model = std::make_shared<PyFaceModel>();
             model->path = path;
             model->model = WithoutGil([&] { return std::make_shared<const FaceModel>(ReadFaceModel(path)); });
             return model;
           }),
           py::arg("path"))
      .def_property_readonly("path", [](const PyFaceModel& m) { return m.path; })
      .def_property_readonly("expression_names", [](const PyFaceModel& m) { return m.model->expression_names; })
      .def_property_readonly("num_vertices", [](const PyFaceModel& m) { return m.model->num_vertices(); })
      .def_property_readonly(
          "triangles",
          [](const PyFaceModel& m) {
            const Eigen::Matrix3Xi& t = m.model->triangles;
            py::array_t<int32_t> out({static_cast<py::ssize_t>(t.cols()), py::ssize_t{3}});
            std::copy(t.data(), t.data() + t.size(), out.mutable_data());
            return out;
          },
          "T×3 vertex ids of the mesh's triangles (counter-clockwise seen from outside).")
      .def("__repr__", [](const PyFaceModel& m) {
        return fmt::format("<gombf.FaceModel {} ({} vertices, {} expressions)>", m.path.string(),
                           m.model->num_vertices(), m.model->num_expressions());
      });

  py::class_<PyTrackResult>(m, "TrackResult", "One frame's tracking result.")
      .def_property_readonly("success", [](const PyTrackResult& r) { return r.frame.success; })
      .def_property_readonly("confidence", [](const PyTrackResult& r) { return r.frame.confidence; })
      .def_property_readonly("frame_number", [](const PyTrackResult& r) { return r.frame.frame_number; })
      .def_property_readonly("timestamp_ms", [](const PyTrackResult& r) { return r.frame.timestamp_ms; })
      .def_property_readonly(
          "source", [](const PyTrackResult& r) { return std::string(ResultOriginName(r.frame.source)); },
          "'tracked', 'initialised' (by the face detector) or 'none'.")
      .def_property_readonly("failure_reason", [](const PyTrackResult& r) { return r.frame.failure_reason; })
      .def_property_readonly("landmarks", &Landmarks,
                             "68×2 float64 (x, y) pixels, iBUG order, in the tracker's pixel convention "
                             "(FaceTracker.pixel_origin); None without a face.")
      .def_property_readonly("blendshapes", &Blendshapes,
                             "dict: the 52 ARKit names → weight in [0, 1]; None without a face.")
      .def_property_readonly("expressions", &Expressions,
                             "dict: the model's expression names → raw regressed weight (not clamped); None "
                             "without a face.")
      .def_property_readonly("rotation_deg", &RotationDegrees, "(yaw, pitch, roll) in degrees; None without a face.")
      .def_property_readonly("translation_cm", &TranslationCm,
                             "(x, y, z) of the model origin in the camera frame (x right, y down, z forward), "
                             "cm; None without a face.")
      .def("vertices", &Vertices, py::arg("frame") = "camera",
           "The posed mesh, N×3 float32 cm: frame='camera' (R·v + t, projects onto the image with the "
           "tracker's camera) or 'model' (identity and expression, no pose).")
      .def("__repr__", &ResultRepr);

  py::class_<PyFaceTracker>(m, "FaceTracker",
                            "The per-frame tracker with its face detector (as `gombf track` runs it).")
      .def(py::init([](std::shared_ptr<PyFaceModel> model, const std::filesystem::path& tracker_path,
                       const py::kwargs& kwargs) {
             TrackerSetup setup = ParseTrackerOptions(kwargs);
             return WithoutGil([&] { return std::make_unique<PyFaceTracker>(std::move(model), tracker_path, setup); });
           }),
           py::arg("model"), py::arg("tracker_path"),
           "FaceTracker(model, tracker_path, **options). Options (tracking/tracker.h TrackerOptions): starts, "
           "confidence_threshold, redetect_interval, redetect_max_interval, identity_frames, threads, "
           "velocity_damping, spread_starts_over_pose, outlier_start_distance, merge_starts_after, "
           "starts_after_merge, verify_every, verify_misses, mirror_track, mirror_starts, mirror_max_disagreement (a "
           "second track on the flipped frames), calibration_frames, calibration_weight, "
           "calibration_max_disagreement (the per-person landmark calibration); the "
           "camera: focal_length_px, principal_point_px=(x, y), calibration_file; shape_predictor (dlib's .dat); "
           "smooth=True (One Euro filtering of the outputs), or smooth={group: {parameter: value}} to change groups "
           "(expression, rotation, translation, landmarks, face_motion; min_cutoff_hz, beta, d_cutoff_hz, predict).")
      .def("track", &PyFaceTracker::Track, py::arg("image"), py::arg("timestamp_ms"),
           "Tracks one frame (H×W×3 uint8 BGR or H×W uint8 grey; every frame the same size, in order). "
           "The GIL is released while the frame is tracked.")
      .def_property_readonly("model", &PyFaceTracker::model)
      .def_property_readonly("tracker_path", &PyFaceTracker::tracker_path)
      .def_property_readonly("options", &PyFaceTracker::options)
      .def_property_readonly("pixel_origin", &PyFaceTracker::pixel_origin,
                             "1: landmarks have the top-left pixel's centre at (1, 1) (iBUG .pts, trackers "
                             "trained on real photos); 0: at (0, 0) (OpenCV's drawing convention).")
      .def_property_readonly("stages", &PyFaceTracker::stages)
      .def_property_readonly("startup_ms", &PyFaceTracker::startup_ms)
      .def("summary", &PyFaceTracker::Summary, "Counts and timings of the frames tracked so far.");

  py::class_<PyFrameSource>(m, "FrameSource",
                            "Frames of a video file, an image folder or a camera; iterating yields "
                            "(image, timestamp_ms) with image H×W×3 uint8 BGR.")
      .def(py::init([](const py::object& spec, int width, int height) {
             const CameraOptions camera{.width = width, .height = height};
             if (py::isinstance<py::int_>(spec) && !py::isinstance<py::bool_>(spec)) {
               const int index = spec.cast<int>();
               return std::make_unique<PyFrameSource>(WithoutGil([&] { return OpenCamera(index, camera); }));
             }
             if (!py::isinstance<py::str>(spec) && !py::hasattr(spec, "__fspath__"))
               throw py::type_error("gombf.FrameSource: give a video file, an image folder or a camera index, not " +
                                    TypeName(spec));
             const std::string path = spec.cast<std::filesystem::path>().string();
             return std::make_unique<PyFrameSource>(WithoutGil([&] { return OpenFrameSource(path, camera); }));
           }),
           py::arg("source"), py::arg("width") = 640, py::arg("height") = 480,
           "FrameSource(path_or_camera_index, width=640, height=480): width and height are asked of a camera.")
      .def("__iter__", [](PyFrameSource& s) -> PyFrameSource& { return s; })
      .def("__next__", &PyFrameSource::Next)
      .def_property_readonly("frame_count", [](const PyFrameSource& s) { return s.source().FrameCount(); })
      .def_property_readonly("fps", [](const PyFrameSource& s) { return s.source().FramesPerSecond(); })
      .def_property_readonly("frame_size",
                             [](const PyFrameSource& s) {
                               const cv::Size size = s.source().FrameSize();
                               return py::make_tuple(size.width, size.height);
                             })
      .def("__repr__", [](const PyFrameSource& s) { return "<gombf.FrameSource " + s.source().Description() + ">"; });
}
