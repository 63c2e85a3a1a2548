// keyfit._keyfit: the conversion layer (convert/) for Python. The package (python/keyfit/)
// wraps it in the documented API; this file only converts: options by name (convert/options.h),
// arrays in and out, outcomes to exceptions. The GIL is released while keyfit reads, fits,
// evaluates and writes.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "convert/fit.h"
#include "convert/fitted.h"
#include "convert/formats.h"
#include "convert/gltf_fit.h"
#include "convert/options.h"
#include "convert/verify.h"
#include "io/csv.h"
#include "io/error.h"
#include "io/formats.h"
#include "io/gltf.h"
#include "keyfit/version.h"

namespace py = pybind11;

namespace keyfit::python {
namespace {

// A Python exception class of the package for each outcome status (set up in the module).
py::object g_errors[6];

// An error with the status it maps to (convert/fit.h's Status), raised as that class.
struct StatusError {
  Status status;
  std::string message;
  std::string report;  // kOutsideTolerance: the report JSON of what missed
};

[[noreturn]] void Raise(Status status, std::string message, std::string report = "") {
  throw StatusError{status, std::move(message), std::move(report)};
}

// Runs f without the GIL; keyfit's exceptions become StatusErrors.
template <typename F>
auto Unlocked(F f) {
  py::gil_scoped_release release;
  try {
    return f();
  } catch (const UsageError& e) {
    Raise(Status::kUsage, e.what());
  } catch (const UnsupportedError& e) {
    Raise(Status::kUnsupported, e.what());
  } catch (const IoError& e) {
    Raise(Status::kBadInput, e.what());
  } catch (const Error& e) {  // ParseError, InvalidArgument
    Raise(Status::kBadInput, e.what());
  }
}

// A read-only array over memory `owner` keeps alive.
template <typename T>
py::array_t<T> View(const T* data, std::vector<py::ssize_t> shape, py::handle owner) {
  std::vector<py::ssize_t> strides(shape.size(), sizeof(T));
  for (std::size_t i = shape.size(); i-- > 1;) strides[i - 1] = strides[i] * shape[i];
  py::array_t<T> a(shape, strides, data, owner);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

// An array that owns `values` (moved into a capsule): no copy.
py::array_t<double> Owning(std::vector<double> values, std::vector<py::ssize_t> shape) {
  auto* held = new std::vector<double>(std::move(values));
  py::capsule owner(held, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  std::vector<py::ssize_t> strides(shape.size(), sizeof(double));
  for (std::size_t i = shape.size(); i-- > 1;) strides[i - 1] = strides[i] * shape[i];
  return py::array_t<double>(shape, strides, held->data(), owner);
}

std::string DofName(Dof dof) {
  switch (dof) {
    case Dof::kXPosition:
      return "Xposition";
    case Dof::kYPosition:
      return "Yposition";
    case Dof::kZPosition:
      return "Zposition";
    case Dof::kXRotation:
      return "Xrotation";
    case Dof::kYRotation:
      return "Yrotation";
    case Dof::kZRotation:
      return "Zrotation";
    case Dof::kQuatW:
      return "Wquaternion";
    case Dof::kQuatX:
      return "Xquaternion";
    case Dof::kQuatY:
      return "Yquaternion";
    case Dof::kQuatZ:
      return "Zquaternion";
    case Dof::kXScale:
      return "Xscale";
    case Dof::kYScale:
      return "Yscale";
    case Dof::kZScale:
      return "Zscale";
    case Dof::kOther:
      break;
  }
  return "";
}

// Options given as a dict of command-line names to texts (the package turns Python values
// into the command's words); a list value sets a repeatable option once per item.
template <typename Request, typename Set>
void SetOptions(Request* r, const py::dict& options, Set set) {
  for (const auto& [key, value] : options) {
    const std::string name = py::str(key);
    if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {
      for (const py::handle item : value) set(r, name, std::string(py::str(item)));
    } else {
      set(r, name, std::string(py::str(value)));
    }
  }
}

FitRequest FitRequestOf(const py::dict& options) {
  FitRequest r;
  r.every_take = false;  // one result: an FBX of several takes gives its only or active one
  try {
    SetOptions(&r, options, SetFitOption);
  } catch (const UsageError& e) {
    Raise(Status::kUsage, e.what());
  }
  return r;
}

// A sampled file: read, or made from arrays.
struct Source {
  std::shared_ptr<const SampledFile> file;
  // Its curves between frames where it has them (an FBX's, CurvesOf of the bytes read), which a
  // fit to glTF or FBX is measured against there, as `keyfit fit` measures it.
  Resample resample;
};

// A skeleton, as read.
struct SkeletonHandle {
  std::shared_ptr<const Skeleton> skeleton;
};

// A fit: held in memory (keys), or written (a glTF) with its report only.
struct Fitted {
  std::shared_ptr<const FittedKeys> keys;  // null for a fit written to glTF
  std::string report;                      // the report JSON (docs/report.md)
  std::vector<std::string> notes, written;
};

std::string ReportOf(const FitOutcome& o) { return FormatFitReport({o}); }

Fitted Finish(FitOutcome o) {
  if (o.status == Status::kOutsideTolerance) {
    std::string report = FormatReportJson(o.files, "fit");
    Raise(o.status, o.message, std::move(report));
  }
  if (o.status != Status::kOk) Raise(o.status, o.message);
  Fitted f;
  f.keys = o.fitted;
  f.report = ReportOf(o);
  f.notes = o.notes;
  f.written = o.written;
  return f;
}

Source Read(const std::string& path, double frame_time_s, const std::string& asf,
            const std::string& animation, const std::string& take) {
  return Unlocked([&] {
    if (!take.empty() && FormatOf(path) != FileFormat::kFbx)
      throw UsageError(path + ": take '" + take + "': only an FBX has takes");
    auto file = std::make_shared<SampledFile>();
    if (IsGltfPath(path)) {
      // A glTF's animation as keyfit measures it: glTF's curve space (quaternions), sampled at
      // its keys, 3 points inside each span and every 1/120 s.
      const GltfScene scene = ReadGltf(path);
      std::size_t a = 0;
      while (a < scene.animations.size() && !animation.empty() &&
             scene.animations[a].name != animation)
        ++a;
      if (a == scene.animations.size())
        throw UsageError(animation.empty() ? path + ": the file has no animation"
                                           : path + ": no animation named '" + animation + "'");
      GltfMotion m = GltfRefitMotion(scene, a, frame_time_s);
      file->path = path;
      file->format = FileFormat::kGltf;
      file->samples = std::move(m.samples);
      file->skeleton = std::move(m.skeleton);
      file->length_unit = "m";
    } else {
      std::string note;
      std::shared_ptr<const std::string> bytes = FbxBytes(path);
      *file = bytes ? ParseFbxInput(*bytes, path, frame_time_s, &note, take)
                    : ReadInput(path, frame_time_s, asf, &note);
      if (!note.empty()) file->notes.push_back(note);
      Resample resample = CurvesOf(*file, std::move(bytes));
      return Source{std::move(file), std::move(resample)};
    }
    return Source{std::move(file), {}};
  });
}

Source FromArrays(py::array_t<double, py::array::c_style | py::array::forcecast> times,
                  py::array_t<double, py::array::c_style | py::array::forcecast> values,
                  const std::vector<std::string>& names, const py::object& skeleton,
                  double frame_time_s, const std::string& name) {
  if (times.ndim() != 1)
    Raise(Status::kUsage, name + ": times must be a 1-D array (one time per frame), not " +
                              std::to_string(times.ndim()) + "-D");
  if (values.ndim() != 2)
    Raise(Status::kUsage, name + ": values must be a 2-D array (frames x channels), not " +
                              std::to_string(values.ndim()) + "-D");
  const auto frames = static_cast<std::size_t>(values.shape(0));
  const auto channels = static_cast<std::size_t>(values.shape(1));
  if (static_cast<std::size_t>(times.shape(0)) != frames)
    Raise(Status::kUsage, name + ": " + std::to_string(times.shape(0)) + " times for " +
                              std::to_string(frames) + " frames of values");
  if (names.size() != channels)
    Raise(Status::kUsage, name + ": " + std::to_string(names.size()) + " channel names for " +
                              std::to_string(channels) + " columns of values");
  auto file = std::make_shared<SampledFile>();
  file->path = name;
  file->format = FileFormat::kCsv;
  for (const std::string& n : names) file->samples.infos.push_back(CsvChannelInfo(n));
  file->samples.times_s.assign(times.data(), times.data() + frames);
  file->samples.values.assign(values.data(), values.data() + frames * channels);
  // A frame time given, or the times' own as a CSV's time column gives it.
  file->samples.frame_time_s = frame_time_s > 0 ? frame_time_s : UniformStep(file->samples.times_s);
  if (!skeleton.is_none()) file->skeleton = *skeleton.cast<SkeletonHandle>().skeleton;
  Unlocked([&] {
    try {
      file->samples.Validate();
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(name + ": " + e.what());
    }
    return 0;
  });
  return Source{std::move(file), {}};
}

Fitted FitPath(const std::string& path, const std::string& output, const py::dict& options) {
  FitRequest r = FitRequestOf(options);
  r.inputs = {path};
  if (!r.tolerance.skeleton.empty() && IsAsfPath(r.tolerance.skeleton) &&
      FormatOf(path) == FileFormat::kAmc)
    r.inputs = {r.tolerance.skeleton, path};
  r.output = output;
  return Finish(Unlocked([&] {
    CheckFitRequest(r);
    return Fit(r, 0);
  }));
}

Fitted FitSource(const Source& source, const std::string& output, const py::dict& options) {
  FitRequest r = FitRequestOf(options);
  r.output = output;
  if (source.file->format == FileFormat::kGltf)
    Raise(Status::kUsage, source.file->path +
                              ": a glTF is refitted from its file: keyfit.fit(path, "
                              "output='OUT.glb')");
  if (!r.tolerance.take.empty())
    Raise(Status::kUsage, "take " + r.tolerance.take +
                              ": samples are one take already; read the take: "
                              "keyfit.read(path, take=NAME)");
  return Finish(Unlocked([&] {
    CheckFitRequest(r);
    return FitSamples(r, *source.file, "", source.resample);
  }));
}

Fitted Write(const Fitted& f, const std::string& path, double frame_time_s, py::object start,
             py::object end) {
  if (!f.keys) Raise(Status::kUsage, "a fit written to glTF holds no keys to write again");
  BakeRequest bake;
  bake.frame_time_s = frame_time_s;
  if (!start.is_none()) bake.start_s = start.cast<double>();
  if (!end.is_none()) bake.end_s = end.cast<double>();
  FitOutcome o = Unlocked([&] { return WriteFitted(*f.keys, path, bake); });
  Fitted written = Finish(std::move(o));
  written.keys = f.keys;
  return written;
}

py::array_t<double> Evaluate(const Fitted& f,
                             py::array_t<double, py::array::c_style | py::array::forcecast> t) {
  if (!f.keys) Raise(Status::kUsage, "a fit written to glTF holds no keys to evaluate");
  if (t.ndim() != 1) Raise(Status::kUsage, "times must be a 1-D array");
  std::vector<double> times(t.data(), t.data() + t.shape(0));
  for (double v : times)
    if (!std::isfinite(v)) Raise(Status::kUsage, "times must be finite numbers");
  std::vector<double> values = Unlocked([&] { return EvaluateFitted(*f.keys, times); });
  return Owning(std::move(values), {static_cast<py::ssize_t>(times.size()),
                                    static_cast<py::ssize_t>(f.keys->keys.clip.size())});
}

py::array_t<double> BakeTimes(const Fitted& f, double frame_time_s, py::object start,
                              py::object end) {
  if (!f.keys) Raise(Status::kUsage, "a fit written to glTF holds no keys to bake");
  std::optional<double> s, e;
  if (!start.is_none()) s = start.cast<double>();
  if (!end.is_none()) e = end.cast<double>();
  std::vector<double> times = Unlocked([&] { return BakeTimesOf(*f.keys, frame_time_s, s, e); });
  const auto n = static_cast<py::ssize_t>(times.size());
  return Owning(std::move(times), {n});
}

py::tuple VerifyPaths(const std::string& source, const std::string& keys, const py::dict& options) {
  VerifyRequest r;
  try {
    SetOptions(&r, options, SetVerifyOption);
  } catch (const UsageError& e) {
    Raise(Status::kUsage, e.what());
  }
  r.source = source;
  r.keys = keys;
  const VerifyOutcome o = Unlocked([&] {
    CheckToleranceArgs(r.tolerance);
    return Verify(r);
  });
  if (o.status != Status::kOk && o.status != Status::kOutsideTolerance) Raise(o.status, o.message);
  return py::make_tuple(o.status == Status::kOk, FormatReportJson(o.files, "verify"));
}

// Each channel's keys as arrays: times, values, in and out slopes, the value arriving where a
// key jumps (NaN where none), the rules, the extrapolations.
py::list Channels(const Fitted& f) {
  py::list out;
  if (!f.keys) return out;
  const Clip& clip = f.keys->keys.clip;
  for (std::size_t c = 0; c < clip.size(); ++c) {
    const std::vector<Keyframe>& keys = clip.channels[c].keys();
    const std::size_t n = keys.size();
    std::vector<double> t(n), v(n), in(n), outs(n), jump(n);
    py::list in_rules, out_rules;
    for (std::size_t k = 0; k < n; ++k) {
      t[k] = keys[k].time_s;
      v[k] = keys[k].value;
      in[k] = keys[k].in_slope_per_s;
      outs[k] = keys[k].out_slope_per_s;
      jump[k] = keys[k].has_jump ? keys[k].in_value : std::nan("");
      in_rules.append(std::string(ToString(keys[k].in_rule)));
      out_rules.append(std::string(ToString(keys[k].out_rule)));
    }
    const auto len = static_cast<py::ssize_t>(n);
    py::dict d;
    const ChannelInfo& info = clip.infos[c];
    d["name"] = info.name;
    d["joint"] = info.joint;
    d["dof"] = DofName(info.dof);
    d["unit"] = info.is_angle() ? "deg" : "units";
    d["times"] = Owning(std::move(t), {len});
    d["values"] = Owning(std::move(v), {len});
    d["in_slopes"] = Owning(std::move(in), {len});
    d["out_slopes"] = Owning(std::move(outs), {len});
    d["in_values"] = Owning(std::move(jump), {len});
    d["in_rules"] = in_rules;
    d["out_rules"] = out_rules;
    d["pre"] = std::string(ToString(clip.channels[c].pre()));
    d["post"] = std::string(ToString(clip.channels[c].post()));
    out.append(d);
  }
  return out;
}

py::list ChannelInfos(const Source& s) {
  py::list out;
  for (const ChannelInfo& info : s.file->samples.infos) {
    py::dict d;
    d["name"] = info.name;
    d["joint"] = info.joint;
    d["dof"] = DofName(info.dof);
    d["unit"] = info.is_angle() ? "deg" : "units";
    out.append(d);
  }
  return out;
}

}  // namespace
}  // namespace keyfit::python

PYBIND11_MODULE(_keyfit, m) {
  using namespace keyfit;
  using namespace keyfit::python;
  m.doc() = "keyfit's conversion layer; use the keyfit package, which documents it.";
  m.attr("__version__") = KEYFIT_VERSION;

  // The exceptions: Error and one class per status, each with its `status` (the command's exit
  // code).
  py::object base = py::reinterpret_steal<py::object>(
      PyErr_NewExceptionWithDoc("keyfit.Error",
                                "A keyfit error: its message names the file and the place; "
                                "`status` is the keyfit command's exit code for it.",
                                PyExc_Exception, nullptr));
  base.attr("status") = 0;
  m.attr("Error") = base;
  const std::pair<Status, const char*> classes[] = {
      {Status::kOutsideTolerance, "OutsideToleranceError"},
      {Status::kUsage, "UsageError"},
      {Status::kBadInput, "InputError"},
      {Status::kWriteFailed, "WriteError"},
      {Status::kUnsupported, "UnsupportedError"}};
  for (const auto& [status, name] : classes) {
    const std::string full = std::string("keyfit.") + name;
    py::object cls =
        py::reinterpret_steal<py::object>(PyErr_NewException(full.c_str(), base.ptr(), nullptr));
    cls.attr("status") = static_cast<int>(status);
    m.attr(name) = cls;
    g_errors[static_cast<int>(status)] = cls;
  }
  g_errors[0] = base;
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const StatusError& e) {
      py::object cls = g_errors[static_cast<int>(e.status)];
      py::object error = cls(e.message);
      error.attr("message") = e.message;
      error.attr("report") =
          e.report.empty() ? py::none() : py::module_::import("json").attr("loads")(e.report);
      PyErr_SetObject(cls.ptr(), error.ptr());
    }
  });

  py::class_<SkeletonHandle>(m, "Skeleton")
      .def_property_readonly("names",
                             [](const SkeletonHandle& s) {
                               std::vector<std::string> n;
                               for (const Joint& j : s.skeleton->joints) n.push_back(j.name);
                               return n;
                             })
      .def_property_readonly("parents",
                             [](const SkeletonHandle& s) {
                               std::vector<int> p;
                               for (const Joint& j : s.skeleton->joints) p.push_back(j.parent);
                               return p;
                             })
      .def_property_readonly("end_sites",
                             [](const SkeletonHandle& s) {
                               std::vector<bool> e;
                               for (const Joint& j : s.skeleton->joints) e.push_back(j.end_site);
                               return e;
                             })
      .def_property_readonly("offsets",
                             [](const SkeletonHandle& s) {
                               std::vector<double> o;
                               for (const Joint& j : s.skeleton->joints)
                                 o.insert(o.end(), j.offset.begin(), j.offset.end());
                               const auto n = static_cast<py::ssize_t>(s.skeleton->joints.size());
                               return Owning(std::move(o), {n, 3});
                             })
      .def_property_readonly("rotation_orders",
                             [](const SkeletonHandle& s) {
                               std::vector<std::string> o;
                               for (const Joint& j : s.skeleton->joints)
                                 o.push_back(Skeleton::RotationOrder(j));
                               return o;
                             })
      .def_property_readonly("channels",
                             [](const SkeletonHandle& s) {
                               std::vector<std::vector<std::string>> c;
                               for (const Joint& j : s.skeleton->joints) {
                                 c.emplace_back();
                                 for (Dof d : j.channels) c.back().push_back(DofName(d));
                               }
                               return c;
                             })
      .def("__len__", [](const SkeletonHandle& s) { return s.skeleton->joints.size(); });

  py::class_<Source>(m, "Source")
      .def_property_readonly("path", [](const Source& s) { return s.file->path; })
      .def_property_readonly(
          "format", [](const Source& s) { return std::string(InfoOf(s.file->format).key); })
      .def_property_readonly("times",
                             [](py::object self) {
                               const Source& s = self.cast<const Source&>();
                               const auto n = static_cast<py::ssize_t>(s.file->samples.frames());
                               return View(s.file->samples.times_s.data(), {n}, self);
                             })
      .def_property_readonly("values",
                             [](py::object self) {
                               const Source& s = self.cast<const Source&>();
                               const Samples& x = s.file->samples;
                               return View(x.values.data(),
                                           {static_cast<py::ssize_t>(x.frames()),
                                            static_cast<py::ssize_t>(x.channels())},
                                           self);
                             })
      .def_property_readonly("channels", &ChannelInfos)
      .def_property_readonly("frame_time",
                             [](const Source& s) { return s.file->samples.frame_time_s; })
      .def_property_readonly("length_unit", [](const Source& s) { return s.file->length_unit; })
      .def_property_readonly("notes", [](const Source& s) { return s.file->notes; })
      .def_property_readonly("skeleton", [](const Source& s) -> py::object {
        if (s.file->skeleton.empty()) return py::none();
        return py::cast(SkeletonHandle{std::shared_ptr<const Skeleton>(s.file, &s.file->skeleton)});
      });

  py::class_<Fitted>(m, "Fitted")
      .def_property_readonly("report", [](const Fitted& f) { return f.report; })
      .def_property_readonly("notes", [](const Fitted& f) { return f.notes; })
      .def_property_readonly("written", [](const Fitted& f) { return f.written; })
      .def_property_readonly("has_keys", [](const Fitted& f) { return f.keys != nullptr; })
      .def_property_readonly("channels", &Channels)
      .def_property_readonly(
          "source",
          [](const Fitted& f) -> py::object {
            if (!f.keys) return py::none();
            return py::cast(Source{std::shared_ptr<const SampledFile>(f.keys, &f.keys->file),
                                   f.keys->resample});
          })
      .def("evaluate", &Evaluate)
      .def("bake_times", &BakeTimes)
      .def("write", &Write);

  m.def("read", &Read);
  m.def("from_arrays", &FromArrays);
  m.def("fit_path", &FitPath);
  m.def("fit_source", &FitSource);
  m.def("verify", &VerifyPaths);
  m.def("fit_option_names", [] { return FitOptionNames(); });
  m.def("verify_option_names", [] { return VerifyOptionNames(); });
}
