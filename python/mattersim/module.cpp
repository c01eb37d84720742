// The Python module `MatterSim`: MatterSim's Python API (its
// src/lib_python/MatterSimPython.cpp: the same class, method and attribute
// names and argument types) over mic's C++ simulator, core/world/mattersim.hpp.
// Rendering is off: states have no `rgb` or `depth` (reading them raises
// AttributeError saying so) and there is no `cbf`, `timingInfo` or `resetTimers`.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "world/mattersim.hpp"

namespace py = pybind11;
using namespace mic::core::mattersim;

namespace {
py::object no_images(const SimState&) {
  throw py::attribute_error("mic's MatterSim renders nothing: states have no rgb or depth images (rendering is off)");
}
}  // namespace

PYBIND11_MODULE(MatterSim, m) {
  m.doc() = "MatterSim's simulator (Matterport3DSimulator) with rendering off, over mic's navigation graphs";
  py::class_<Viewpoint, ViewpointPtr>(m, "ViewPoint")
      .def_readonly("viewpointId", &Viewpoint::viewpointId)
      .def_readonly("ix", &Viewpoint::ix)
      .def_readonly("x", &Viewpoint::x)
      .def_readonly("y", &Viewpoint::y)
      .def_readonly("z", &Viewpoint::z)
      .def_readonly("rel_heading", &Viewpoint::rel_heading)
      .def_readonly("rel_elevation", &Viewpoint::rel_elevation)
      .def_readonly("rel_distance", &Viewpoint::rel_distance);
  py::class_<SimState, SimStatePtr>(m, "SimState")
      .def_readonly("scanId", &SimState::scanId)
      .def_readonly("step", &SimState::step)
      .def_property_readonly("rgb", &no_images)
      .def_property_readonly("depth", &no_images)
      .def_readonly("location", &SimState::location)
      .def_readonly("heading", &SimState::heading)
      .def_readonly("elevation", &SimState::elevation)
      .def_readonly("viewIndex", &SimState::viewIndex)
      .def_readonly("navigableLocations", &SimState::navigableLocations);
  py::class_<Simulator>(m, "Simulator")
      .def(py::init<>())
      .def("setDatasetPath", &Simulator::setDatasetPath)
      .def("setNavGraphPath", &Simulator::setNavGraphPath)
      .def("setRenderingEnabled", &Simulator::setRenderingEnabled)
      .def("setCameraResolution", &Simulator::setCameraResolution)
      .def("setCameraVFOV", &Simulator::setCameraVFOV)
      .def("setElevationLimits", &Simulator::setElevationLimits)
      .def("setDiscretizedViewingAngles", &Simulator::setDiscretizedViewingAngles)
      .def("setRestrictedNavigation", &Simulator::setRestrictedNavigation)
      .def("setPreloadingEnabled", &Simulator::setPreloadingEnabled)
      .def("setDepthEnabled", &Simulator::setDepthEnabled)
      .def("setBatchSize", &Simulator::setBatchSize)
      .def("setCacheSize", &Simulator::setCacheSize)
      .def("setSeed", &Simulator::setSeed)
      .def("initialize", &Simulator::initialize)
      .def("newEpisode", &Simulator::newEpisode)
      .def("newRandomEpisode", &Simulator::newRandomEpisode)
      .def("getState", &Simulator::getState)
      .def("makeAction", &Simulator::makeAction)
      .def("close", &Simulator::close);
}
