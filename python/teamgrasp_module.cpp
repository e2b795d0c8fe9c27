// The Python module `teamgrasp` (pybind11): the Planner of
// <teamgrasp/planner.hpp> with its requests, changes and results as Python
// objects and NumPy arrays. The GIL is released while a search runs.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <stop_token>

#include "teamgrasp/planner.hpp"

namespace py = pybind11;
using namespace teamgrasp;

namespace {

py::array_t<double> array_of(const double* p, std::size_t n) {
  py::array_t<double> a(static_cast<py::ssize_t>(n));
  std::copy(p, p + n, a.mutable_data());
  return a;
}

py::array_t<double> matrix_of(const formats::Pose& pose) {
  py::array_t<double> a({4, 4});
  auto m = a.mutable_unchecked<2>();
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) m(i, j) = pose.matrix()(i, j);
  return a;
}

// The plan as plain Python objects: per operation its inputs, each a dict
// with NumPy arrays for the base, the joints and the grasp pose.
py::dict plan_dict(const formats::PlanFile& f) {
  py::dict d;
  d["status"] = f.status;
  d["regrasps"] = f.regrasps;
  py::list robots;
  for (const auto& r : f.robots) robots.append(py::dict(py::arg("name") = r.name, py::arg("type") = r.type, py::arg("index") = r.robot));
  d["robots"] = robots;
  py::list ops;
  for (const auto& o : f.operations) {
    py::list inputs;
    for (const auto& in : o.inputs) {
      py::dict x;
      x["input"] = in.input;
      x["variable"] = in.variable;
      x["robot"] = in.robot_name;
      x["robot_type"] = in.robot_type;
      x["value"] = in.value;
      x["part"] = in.part;
      x["grasp"] = in.grasp;
      x["grasp_pose"] = matrix_of(in.grasp_pose);
      x["width"] = in.width;
      x["base"] = array_of(in.base, 3);
      std::vector<double> q;
      py::list names;
      for (const auto& [n, v] : in.joints) {
        names.append(n);
        q.push_back(v);
      }
      x["joint_names"] = names;
      x["joints"] = array_of(q.data(), q.size());
      x["opening"] = in.opening;
      inputs.append(x);
    }
    ops.append(py::dict(py::arg("name") = o.name, py::arg("output") = o.output, py::arg("inputs") = inputs));
  }
  d["operations"] = ops;
  py::list transfers;
  for (const auto& t : f.transfers)
    transfers.append(py::dict(py::arg("assembly") = t.assembly, py::arg("from_operation") = t.from_operation,
                              py::arg("to_operation") = t.to_operation, py::arg("robot") = t.robot_name,
                              py::arg("source") = t.source, py::arg("consumer") = t.consumer));
  d["transfers"] = transfers;
  py::list carrying;
  for (const auto& c : f.carrying)
    carrying.append(py::dict(py::arg("robot") = c.robot_name, py::arg("assembly") = c.assembly,
                             py::arg("from_operation") = c.from_operation, py::arg("to_operation") = c.to_operation,
                             py::arg("through") = c.through));
  d["carrying"] = carrying;
  return d;
}

Obstacle obstacle_of(const py::handle& h) {
  Obstacle o;
  py::object size, pose;
  if (py::isinstance<py::dict>(h)) {
    const auto d = py::reinterpret_borrow<py::dict>(h);
    if (!d.contains("size") || !d.contains("pose")) throw py::value_error("an obstacle is {\"size\": [3 numbers], \"pose\": [6 numbers]}");
    size = d["size"];
    pose = d["pose"];
  } else {
    const auto t = py::reinterpret_borrow<py::sequence>(h);
    if (py::len(t) != 2) throw py::value_error("an obstacle is (size, pose) or {\"size\": ..., \"pose\": ...}");
    size = t[0];
    pose = t[1];
  }
  const auto s = size.cast<std::vector<double>>();
  const auto p = pose.cast<std::vector<double>>();
  if (s.size() != 3 || p.size() != 6) throw py::value_error("an obstacle's size has 3 numbers and its pose 6");
  std::copy(s.begin(), s.end(), o.size.begin());
  std::copy(p.begin(), p.end(), o.pose.begin());
  return o;
}

// A stop source Python code can hand to plan() and trigger from another thread.
struct StopSource {
  std::stop_source source;
  void request_stop() { source.request_stop(); }
  bool stop_requested() const { return source.stop_requested(); }
};

}  // namespace

namespace {

// Error as a Python exception with the file and the reason as attributes.
void def_error(py::module_& m) {
  static py::exception<Error> error(m, "Error", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      PyObject* type = error.ptr();
      py::object inst = py::reinterpret_steal<py::object>(PyObject_CallFunction(type, "s", e.what()));
      inst.attr("file") = e.file();
      inst.attr("reason") = e.reason();
      PyErr_SetObject(type, inst.ptr());
    }
  });
}

void def_stop_source(py::module_& m) {
  py::class_<StopSource>(m, "StopSource", "Cancels a running plan() from another thread: pass it as stop=, then call request_stop().")
      .def(py::init<>())
      .def("request_stop", &StopSource::request_stop)
      .def_property_readonly("stop_requested", &StopSource::stop_requested);
}

void def_result(py::module_& m) {
  py::class_<Result>(m, "Result", "What a plan request gives: status, termination, the plan")
      .def_property_readonly("status", [](const Result& r) { return to_string(r.status); })
      .def_property_readonly("termination", [](const Result& r) { return to_string(r.termination); })
      .def_property_readonly("reason", [](const Result& r) { return r.reason; })
      .def_property_readonly("infeasible_operation", [](const Result& r) -> py::object {
        if (r.infeasible_operation < 0) return py::none();
        return py::str(r.infeasible_operation_name);
      })
      .def_property_readonly("has_plan", &Result::has_plan)
      .def_property_readonly("regrasps", [](const Result& r) { return r.regrasps; })
      .def_property_readonly("transfers", [](const Result& r) { return r.transfers; })
      .def_property_readonly("seconds", [](const Result& r) { return r.total; })
      .def_property_readonly("changes", [](const Result& r) {
        return py::dict(py::arg("robots_unavailable") = r.changes.robots_unavailable, py::arg("values") = r.changes.values,
                        py::arg("excluded") = r.changes.excluded, py::arg("masked_by_obstacles") = r.changes.masked_by_obstacles,
                        py::arg("seconds") = r.changes.seconds);
      })
      .def_property_readonly("threads", [](const Result& r) {
        py::list l;
        for (const auto& t : r.threads)
          l.append(py::dict(py::arg("algorithm") = t.algorithm, py::arg("termination") = t.termination,
                            py::arg("seconds") = t.seconds, py::arg("nodes") = t.nodes, py::arg("steps") = t.steps));
        return l;
      })
      .def_property_readonly("plan", [](const Result& r) -> py::object {
        if (!r.has_plan()) return py::none();
        return plan_dict(r.plan);
      })
      .def("to_json", &Result::to_json, "The plan file's text (formats/README.md, \"Plan file\")")
      .def("__repr__", [](const Result& r) {
        return std::string("<teamgrasp.Result ") + to_string(r.status) + ", " + std::to_string(r.regrasps) + " regrasps, " +
               to_string(r.termination) + ">";
      });
}

// Planner.plan: one request from keyword arguments, searched without the GIL.
Result plan_request(const Planner& p, const std::string& algorithm, double time_limit, std::uint64_t seed, int threads,
                    const std::vector<std::string>& unavailable,
                    const std::vector<std::pair<std::string, std::int64_t>>& excluded, const py::list& obstacles,
                    StopSource* stop, py::object on_improvement) {
  Request q;
  const auto a = parse_algorithm(algorithm);
  if (!a) throw py::value_error("algorithm must be anytime, exact, naive, portfolio or all-regrasps, got \"" + algorithm + "\"");
  q.algorithm = *a;
  q.time_limit = time_limit;
  q.seed = seed;
  q.threads = threads;
  q.changes.unavailable = unavailable;
  for (const auto& [v, i] : excluded) q.changes.excluded.push_back({v, i});
  for (const auto& o : obstacles) q.changes.obstacles.push_back(obstacle_of(o));
  if (stop) q.stop = stop->source.get_token();
  if (!on_improvement.is_none())
    q.on_improvement = [on_improvement](const Improvement& imp) {
      py::gil_scoped_acquire gil;
      py::object r = on_improvement(py::dict(py::arg("seconds") = imp.seconds, py::arg("regrasps") = imp.regrasps,
                                             py::arg("transfers") = imp.transfers, py::arg("algorithm") = imp.algorithm));
      return r.is_none() || r.cast<bool>();
    };
  py::gil_scoped_release release;
  return p.plan(q);
}

void def_planner(py::module_& m) {
  py::class_<Planner, std::shared_ptr<Planner>>(m, "Planner", "Opens a cache once and plans any number of requests")
      .def(py::init([](const std::string& path) { return std::make_shared<Planner>(path); }), py::arg("path"))
      .def_property_readonly("path", &Planner::path)
      .def_property_readonly("robots", [](const Planner& p) {
        std::vector<std::string> names;
        for (const auto& r : p.robots()) names.push_back(r.name);
        return names;
      })
      .def_property_readonly("variables", &Planner::variables)
      .def_property_readonly("operations", &Planner::operations)
      .def_property_readonly("has_geometry", &Planner::has_geometry)
      .def(
          "plan", &plan_request, py::arg("algorithm") = "exact", py::arg("time_limit") = 1.0, py::arg("seed") = 1, py::arg("threads") = 2,
          py::arg("unavailable") = std::vector<std::string>{},
          py::arg("excluded") = std::vector<std::pair<std::string, std::int64_t>>{}, py::arg("obstacles") = py::list(),
          py::arg("stop") = nullptr, py::arg("on_improvement") = py::none(),
          "Plans one request. unavailable: robot names; excluded: (variable, value) pairs; obstacles: "
          "{\"size\": [sx, sy, sz], \"pose\": [x, y, z, roll, pitch, yaw]} or (size, pose); stop: a StopSource; "
          "on_improvement(dict) returning False stops the search. The GIL is released while it searches.");
}

}  // namespace

PYBIND11_MODULE(teamgrasp, m) {
  m.doc() = "teamgrasp: grasp plans for a team of mobile manipulators, online from a precomputed cache";
  def_error(m);
  def_stop_source(m);
  def_result(m);
  def_planner(m);
}
