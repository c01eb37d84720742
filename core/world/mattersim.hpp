// MatterSim's simulator (peteanderson80/Matterport3DSimulator) with rendering
// off, over mic's navigation graphs: the same settings, episodes, actions,
// states and errors, computed in the same arithmetic (MatterSim keeps
// positions and directions in float32 through glm, angles in double), so
// states agree with the real one to within 1e-6 and in every discrete part
// (ids, order, viewIndex, step). The names are MatterSim's, so that its
// Python module (python/mattersim/) and VLN code read one-to-one.
//
// What MatterSim does that is kept on purpose: settings other than camera
// resolution/VFOV are ignored once initialized; initialize() appends
// batchSize states each time it is called; getState() hands out the live
// states; `ix` is the viewpoint's position in its connectivity file
// (excluded records count); newRandomEpisode draws start headings from a
// fresh default-seeded engine on every call and start viewpoints from the
// graphs' engine, seeded once by the first simulator that loads them.
#pragma once

#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <vector>

#include "world/world.hpp"

namespace mic::core::mattersim {

struct Viewpoint {
  std::string viewpointId;
  unsigned int ix = 0;  // position in the scan's connectivity file
  double x = 0, y = 0, z = 0;
  double rel_heading = 0, rel_elevation = 0, rel_distance = 0;
};
using ViewpointPtr = std::shared_ptr<Viewpoint>;

struct SimState {
  std::string scanId;
  unsigned int step = 0;
  ViewpointPtr location;  // null before the first episode
  double heading = 0, elevation = 0;
  unsigned int viewIndex = 0;  // set only with discretized viewing angles
  // Index 0 is the current viewpoint; the others by angular distance from the view centre.
  std::vector<ViewpointPtr> navigableLocations;
};
using SimStatePtr = std::shared_ptr<SimState>;

// MatterSim's numbers for the neighbours of a viewpoint seen from a camera
// pose (populateNavigable before its field-of-view test).
class CameraView {
 public:
  struct Relative {
    double rel_heading, rel_elevation, rel_distance;
    double cos_angle;  // between the camera's heading and the neighbour's, on the horizontal plane
  };
  CameraView(double heading, double elevation);
  Relative towards(const NavGraph& g, int here, int there) const;

 private:
  float horizon_x_, horizon_y_;  // glm::vec3 camera_horizon_dir, in float as MatterSim keeps it
  double elevation_;
};

// The view of a neighbour that DUET's features index (reverie/env.py
// make_candidate over MatterSim with DUET's camera: 640x480, VFOV 60 degrees,
// discretized, restricted navigation): of the 36 views from which it is
// navigable, the one where sqrt(rel_heading^2 + rel_elevation^2) is smallest
// (the first on ties, in view order).
int duet_view_index(const NavGraph& g, int here, int there);

// The graphs simulators navigate, with the random engine MatterSim's NavGraph
// keeps for random start viewpoints.
class Graphs {
 public:
  Graphs(std::shared_ptr<const World> world, int seed);
  // The graphs of a navGraphPath folder (scans.txt and {scan}_connectivity.json),
  // loaded once per process and folder; the first caller's seed seeds them.
  // Missing files are std::invalid_argument with MatterSim's messages.
  static std::shared_ptr<Graphs> shared(const std::string& nav_graph_path, int seed);

  const World& world() const { return *world_; }
  const NavGraph& graph(const std::string& scan) const;  // std::out_of_range when not a scan here
  // MatterSim's NavGraph::index: the file position; std::invalid_argument when excluded or unknown.
  unsigned int index(const std::string& scan, const std::string& viewpoint) const;
  // MatterSim's NavGraph::randomViewpoint: a uniform record, then the next included one.
  std::string random_viewpoint(const std::string& scan);

 private:
  std::shared_ptr<const World> world_;
  std::default_random_engine generator_;
  std::mutex mutex_;
};

class Simulator {
 public:
  Simulator() = default;                                // graphs from navGraphPath, at the first episode
  explicit Simulator(std::shared_ptr<Graphs> graphs);  // over graphs already loaded

  void setDatasetPath(const std::string& path);  // accepted: images only
  void setNavGraphPath(const std::string& path);
  // True (MatterSim's default) is std::runtime_error here and at initialize(): no images.
  void setRenderingEnabled(bool value);
  void setCameraResolution(int width, int height);
  void setCameraVFOV(double vfov);
  bool setElevationLimits(double min, double max);
  void setDiscretizedViewingAngles(bool value);
  void setRestrictedNavigation(bool value);
  void setPreloadingEnabled(bool value);  // accepted: images only
  void setDepthEnabled(bool value);       // true: std::runtime_error (no images here)
  void setBatchSize(unsigned int size);
  void setCacheSize(unsigned int size);  // accepted: textures only
  void setSeed(int seed);

  void initialize();
  void newEpisode(const std::vector<std::string>& scanId, const std::vector<std::string>& viewpointId,
                  const std::vector<double>& heading, const std::vector<double>& elevation);
  void newRandomEpisode(const std::vector<std::string>& scanId);
  const std::vector<SimStatePtr>& getState() const { return states_; }
  void makeAction(const std::vector<unsigned int>& index, const std::vector<double>& heading,
                  const std::vector<double>& elevation);
  void close() { initialized_ = false; }

 private:
  static constexpr int kHeadingCount = 12;               // discretized headings
  static constexpr double kPi = 3.14159265358979323846;  // M_PI
  static constexpr double kElevationIncrement = kPi / 6.0;

  Graphs& graphs();
  void populateNavigable();
  void setHeadingElevation(const std::vector<double>& heading, const std::vector<double>& elevation);

  std::shared_ptr<Graphs> graphs_;
  std::vector<SimStatePtr> states_;
  bool initialized_ = false;
  bool renderingEnabled_ = true;  // MatterSim's default: initialize() refuses it
  bool discretizeViews_ = false;
  bool restrictedNavigation_ = true;
  bool preloadImages_ = false;
  int width_ = 320, height_ = 240;
  int randomSeed_ = 1;
  unsigned int batchSize_ = 1;
  double vfov_ = 0.8;
  double minElevation_ = -0.94, maxElevation_ = 0.94;
  std::string navGraphPath_ = "./connectivity";
  std::string datasetPath_ = "./data/v1/scans/";
};

}  // namespace mic::core::mattersim
